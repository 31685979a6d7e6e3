#!/usr/bin/env bash
# Installs MRI on a companion board: the service binaries and `mri`, the QoS profiles and the
# headset page, one config file per service in /etc/mri, the systemd units and mri.target, and a
# dedicated `mri` user whose state directory (/var/lib/mri) keeps the saved map.
#
#   deploy/install.sh                       build/ into /usr/local, /etc (as root)
#   deploy/install.sh --prefix /opt/mri --etc /opt/mri/etc --no-user --no-systemctl
#   deploy/install.sh --dry-run             print what it would do, change nothing
#
# Options: --build DIR (default build/), --prefix DIR (binaries in DIR/bin, data in DIR/share/mri),
# --etc DIR (config in DIR/mri, units in DIR/systemd/system), --no-user (do not create the user),
# --no-systemctl (do not reload systemd or enable mri.target), --security (make the DDS Security CA,
# certificates and signed permissions in DIR/mri/security and switch security on), --dry-run.
# Existing config files in DIR/mri are kept (the new defaults go beside them as *.yaml.new).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$root/build prefix=/usr/local etc=/etc user=1 systemctl=1 dry=0 security=0
while [ $# -gt 0 ]; do
  case $1 in
    --build) build=$2; shift 2 ;;
    --prefix) prefix=$2; shift 2 ;;
    --etc) etc=$2; shift 2 ;;
    --no-user) user=0; shift ;;
    --no-systemctl) systemctl=0; shift ;;
    --dry-run) dry=1; shift ;;
    --security) security=1; shift ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "install.sh: unknown option $1 (--help)" >&2; exit 64 ;;
  esac
done
bindir=$prefix/bin datadir=$prefix/share/mri docdir=$prefix/share/doc/mri confdir=$etc/mri unitdir=$etc/systemd/system
binaries=(mri mri_mapping mri_planning mri_admittance mri_headset_gateway mri_px4_bridge mri_foxglove)
services=(mapping planning admittance headset_gateway px4_bridge foxglove_bridge)

run() {
  echo "+ $*"
  [ $dry -eq 1 ] || "$@"
}
render() {  # template -> destination, with the install's paths
  echo "+ render $1 -> $2"
  [ $dry -eq 1 ] && return 0
  sed -e "s|@BINDIR@|$bindir|g" -e "s|@CONFDIR@|$confdir|g" -e "s|@DATADIR@|$datadir|g" -e "s|@DOCDIR@|$docdir|g" "$1" > "$2"
}

for b in "${binaries[@]}"; do
  [ -x "$build/bin/$b" ] || { echo "install.sh: $build/bin/$b is missing: build first (deploy/setup.sh)" >&2; exit 1; }
done
run install -d "$bindir" "$datadir/qos" "$datadir/web" "$docdir" "$confdir" "$unitdir"
for b in "${binaries[@]}"; do run install -m 0755 "$build/bin/$b" "$bindir/$b"; done
run install -m 0644 "$root/config/qos/mri_qos.xml" "$datadir/qos/mri_qos.xml"
run install -m 0644 "$root/README.md" "$docdir/README.md"
run cp -r "$root/docs" "$docdir/"                 # the reference pages the README links to
run cp -r "$root/services/headset_gateway/web/." "$datadir/web/"
for s in "${services[@]}"; do
  dest=$confdir/$s.yaml
  [ -e "$dest" ] && dest=$dest.new
  tmp=$(mktemp)
  # The board's choices over the defaults: the map persists in the state directory, the page is served.
  case $s in
    mapping) sed -e 's|^  map_path: "".*|  map_path: /var/lib/mri/map.mrimap   # StateDirectory= of mri-mapping.service|' "$root/config/$s.yaml" > "$tmp" ;;
    headset_gateway) sed -e "s|^  web_root: \"\".*|  web_root: $datadir/web|" "$root/config/$s.yaml" > "$tmp" ;;
    *) cp "$root/config/$s.yaml" "$tmp" ;;
  esac
  run install -m 0644 "$tmp" "$dest"
  rm -f "$tmp"
done
# The services' configs must agree with each other (map/local covers the planner's horizon, ...).
run "$bindir/mri" config check "$confdir"
env_dest=$confdir/mri.env
[ -e "$env_dest" ] && env_dest=$env_dest.new
render "$root/deploy/systemd/mri.env" "$env_dest"
if [ $security -eq 1 ]; then
  run "$root/deploy/security/make-pki.sh" "$confdir/security"
  [ $dry -eq 1 ] || sed -i "s|^#MRI_SECURITY_DIR=|MRI_SECURITY_DIR=|" "$env_dest"
  [ $user -eq 1 ] && [ $dry -eq 0 ] && chown -R mri "$confdir/security" 2>/dev/null || true
fi
for u in "$root"/deploy/systemd/*.service "$root"/deploy/systemd/mri.target; do
  render "$u" "$unitdir/$(basename "$u")"
done
if [ $user -eq 1 ] && ! id mri >/dev/null 2>&1; then
  run useradd --system --no-create-home --home-dir /var/lib/mri --shell /usr/sbin/nologin mri
fi
if [ $systemctl -eq 1 ]; then
  run systemctl daemon-reload
  run systemctl enable mri.target
  echo "installed; start the pipeline with: systemctl start mri.target"
else
  echo "installed into $prefix and $etc"
fi
