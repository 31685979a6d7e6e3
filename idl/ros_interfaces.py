#!/usr/bin/env python3
"""The project's IDL as ROS 2 sees it: .msg files, ros2msg schema texts and REP-2011 type hashes.

Reads the rosidl-style IDL files under idl/ (modules pkg::msg, one struct per file, constants in a
<Type>_Constants module) and writes, into OUT:

  ros2/<pkg>/msg/<Type>.msg    the message definition (fields, constants, comments)
  ros2/mri_msgs/package.xml, CMakeLists.txt
                               mri_msgs as a ROS 2 package (rosidl_generate_interfaces), so that
                               a ROS 2 workspace builds the pipeline's own types
  ros_types.cpp                a table for the C++ side: for every type its DDS name, its ROS name
                               (pkg/msg/Type), its ros2msg schema with every dependency (MCAP,
                               Foxglove) and its RIHS01 type hash (REP-2011)

Usage: ros_interfaces.py IDL_ROOT OUT FILE.idl...   (FILE relative to IDL_ROOT)
       ros_interfaces.py --hash IDL_ROOT pkg/msg/Type   (prints one type hash)
"""
import hashlib
import json
import os
import re
import sys

# REP-2011 / type_description_interfaces FieldType ids.
PRIMITIVE_IDS = {
    'int8': 2, 'uint8': 3, 'int16': 4, 'uint16': 5, 'int32': 6, 'uint32': 7, 'int64': 8, 'uint64': 9,
    'float': 10, 'double': 11, 'long double': 12, 'char': 13, 'wchar': 14, 'boolean': 15, 'octet': 16,
    'string': 17, 'wstring': 18,
}
NESTED_ID = 1
BOUNDED_STRING_ID = 21
ARRAY_OFFSET, BOUNDED_SEQUENCE_OFFSET, SEQUENCE_OFFSET = 48, 96, 144

# IDL spellings of the same primitive.
IDL_ALIASES = {
    'unsigned short': 'uint16', 'short': 'int16', 'unsigned long': 'uint32', 'long': 'int32',
    'unsigned long long': 'uint64', 'long long': 'int64', 'int64_t': 'int64', 'uint64_t': 'uint64',
}
# .msg spellings of the IDL primitives.
MSG_NAMES = {'boolean': 'bool', 'octet': 'byte', 'float': 'float32', 'double': 'float64'}


class Field:
    def __init__(self, base, name, array=None, sequence=False, bound=None, string_bound=None, comment=''):
        self.base = base                  # primitive name, or pkg/msg/Type
        self.name = name
        self.array = array                # fixed array size
        self.sequence = sequence
        self.bound = bound                # bounded sequence capacity
        self.string_bound = string_bound  # bounded string capacity
        self.comment = comment

    @property
    def nested(self):
        return '/' in self.base

    def type_description(self):
        if self.nested:
            tid = NESTED_ID
        elif self.base == 'string' and self.string_bound is not None:
            tid = BOUNDED_STRING_ID
        else:
            tid = PRIMITIVE_IDS[self.base]
        capacity = 0
        if self.array is not None:
            tid += ARRAY_OFFSET
            capacity = self.array
        elif self.sequence and self.bound is not None:
            tid += BOUNDED_SEQUENCE_OFFSET
            capacity = self.bound
        elif self.sequence:
            tid += SEQUENCE_OFFSET
        return {'type_id': tid, 'capacity': capacity, 'string_capacity': self.string_bound or 0,
                'nested_type_name': self.base if self.nested else ''}

    def msg_type(self, package):
        if self.nested:
            pkg, _, name = self.base.split('/')
            t = name if pkg == package else pkg + '/' + name
        else:
            t = MSG_NAMES.get(self.base, self.base)
            if self.base == 'string' and self.string_bound is not None:
                t = 'string<=%d' % self.string_bound
        if self.array is not None:
            t += '[%d]' % self.array
        elif self.sequence:
            t += '[<=%d]' % self.bound if self.bound is not None else '[]'
        return t


class Message:
    def __init__(self, ros_name, comment=''):
        self.ros_name = ros_name          # pkg/msg/Type
        self.fields = []
        self.constants = []               # (msg type, name, value text, comment)
        self.comment = comment

    @property
    def package(self):
        return self.ros_name.split('/')[0]

    @property
    def dds_name(self):
        pkg, kind, name = self.ros_name.split('/')
        return '%s::%s::dds_::%s_' % (pkg, kind, name)

    def msg_text(self):
        lines = ['# ' + c for c in self.comment.splitlines()] if self.comment else []
        for t, name, value, comment in self.constants:
            lines.append('%s %s=%s%s' % (t, name, value, '  # ' + comment if comment else ''))
        for f in self.fields:
            lines.append('%s %s%s' % (f.msg_type(self.package), f.name, '  # ' + f.comment if f.comment else ''))
        return '\n'.join(lines) + '\n'


def strip_preprocessor(text):
    return '\n'.join(l for l in text.splitlines() if not l.lstrip().startswith('#'))


def parse_type(text):
    """An IDL type spelling -> (base, sequence, bound, string_bound)."""
    text = ' '.join(text.split())
    m = re.fullmatch(r'sequence<\s*(.+?)\s*(?:,\s*(\d+))?\s*>', text)
    if m:
        base, _, _, string_bound = parse_type(m.group(1))
        return base, True, int(m.group(2)) if m.group(2) else None, string_bound
    m = re.fullmatch(r'string\s*<\s*(\d+)\s*>', text)
    if m:
        return 'string', False, None, int(m.group(1))
    text = IDL_ALIASES.get(text, text)
    if '::' in text:
        pkg, kind, name = text.split('::')
        return '%s/%s/%s' % (pkg, kind, name), False, None, None
    if text not in PRIMITIVE_IDS:
        raise ValueError('unknown IDL type %r' % text)
    return text, False, None, None


def parse_idl(path):
    """The one struct an IDL file defines, with its constants."""
    raw = open(path, encoding='utf-8').read()
    text = strip_preprocessor(raw)
    mods = re.findall(r'module\s+(\w+)\s*\{', text)
    if len(mods) < 2:
        raise ValueError('%s: no pkg::msg module' % path)
    package, kind = mods[0], mods[1]
    struct = re.search(r'struct\s+(\w+)\s*\{(.*?)\n\s*\};', text, re.S)
    if not struct:
        raise ValueError('%s: no struct' % path)
    name = struct.group(1)
    # The comment lines at the top of the file (before any preprocessor line) describe the type.
    head = []
    for l in raw.splitlines():
        if l.startswith('//'):
            head.append(l[2:].strip())
        else:
            break
    msg = Message('%s/%s/%s' % (package, kind, name), '\n'.join(head))
    consts = re.search(r'module\s+%s_Constants\s*\{(.*?)\};' % name, text, re.S)
    if consts:
        for line in consts.group(1).splitlines():
            m = re.match(r'\s*const\s+(.+?)\s+(\w+)\s*=\s*(.+?)\s*;\s*(?://\s*(.*))?$', line)
            if m:
                base, _, _, _ = parse_type(m.group(1))
                value = m.group(3)
                if base == 'string':
                    value = value.strip('"')
                msg.constants.append((MSG_NAMES.get(base, base), m.group(2), value, (m.group(4) or '').strip()))
    for line in struct.group(2).splitlines():
        comment = ''
        if '//' in line:
            line, comment = line.split('//', 1)
            comment = comment.strip()
        line = re.sub(r'@\w+(\s*\([^)]*\))?', '', line).strip()
        if not line:
            continue
        m = re.fullmatch(r'(.+?)\s+(\w+)\s*(?:\[\s*(\d+)\s*\])?\s*;', line)
        if not m:
            raise ValueError('%s: cannot read the field %r' % (path, line))
        base, sequence, bound, string_bound = parse_type(m.group(1))
        msg.fields.append(Field(base, m.group(2), int(m.group(3)) if m.group(3) else None, sequence, bound, string_bound,
                                comment))
    return msg


def load_all(root, files):
    messages = {}
    for rel in files:
        m = parse_idl(os.path.join(root, rel))
        messages[m.ros_name] = m
    for m in messages.values():
        for f in m.fields:
            if f.nested and f.base not in messages:
                raise ValueError('%s: field %s refers to %s, which no IDL file defines' % (m.ros_name, f.name, f.base))
    return messages


def dependencies(messages, name):
    """Every type name refers to, directly or not, sorted by name."""
    seen, todo = set(), [name]
    while todo:
        for f in messages[todo.pop()].fields:
            if f.nested and f.base not in seen:
                seen.add(f.base)
                todo.append(f.base)
    return sorted(seen)


def description(m):
    return {'type_name': m.ros_name,
            'fields': [{'name': f.name, 'type': f.type_description()} for f in m.fields]}


def type_hash(messages, name):
    """RIHS01: SHA-256 of the type description as rosidl_generator_type_description writes it."""
    d = {'type_description': description(messages[name]),
         'referenced_type_descriptions': [description(messages[n]) for n in dependencies(messages, name)]}
    return 'RIHS01_' + hashlib.sha256(json.dumps(d, separators=(', ', ': ')).encode()).hexdigest()


def schema(messages, name):
    """The ros2msg schema of MCAP and Foxglove: the definition, then each dependency after a line of
    80 '=' and 'MSG: pkg/msg/Type'."""
    parts = [messages[name].msg_text()]
    for n in dependencies(messages, name):
        parts.append('=' * 80 + '\nMSG: ' + n + '\n' + messages[n].msg_text())
    return ''.join(parts)


def cxx_string(s):
    out = []
    for line in s.splitlines(True):
        out.append('"' + line.replace('\\', '\\\\').replace('"', '\\"').replace('\n', '\\n') + '"')
    return '\n      '.join(out) if out else '""'


PACKAGE_XML = '''<?xml version="1.0"?>
<package format="3">
  <name>mri_msgs</name>
  <version>0.1.0</version>
  <description>The message types of the MRI pipeline (mixed-reality human-drone collaboration),
    generated from its IDL.</description>
  <maintainer email="mri@example.org">MRI</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
%s
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
'''

CMAKE = '''cmake_minimum_required(VERSION 3.8)
project(mri_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
%s
rosidl_generate_interfaces(${PROJECT_NAME}
%s
  DEPENDENCIES %s)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
'''


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    old = open(path, encoding='utf-8').read() if os.path.exists(path) else None
    if old != text:
        with open(path, 'w', encoding='utf-8') as f:
            f.write(text)


def main(argv):
    if len(argv) == 4 and argv[1] == '--hash':
        root, name = argv[2], argv[3]
        files = [os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs if f.endswith('.idl')]
        print(type_hash(load_all(root, files), name))
        return 0
    if len(argv) < 4:
        sys.stderr.write(__doc__)
        return 2
    root, out, files = argv[1], argv[2], argv[3:]
    messages = load_all(root, files)
    for m in messages.values():
        pkg, kind, name = m.ros_name.split('/')
        write(os.path.join(out, 'ros2', pkg, kind, name + '.msg'), m.msg_text())
    ours = sorted(n for n in messages if n.startswith('mri_msgs/'))
    deps = sorted({f.base.split('/')[0] for n in ours for f in messages[n].fields if f.nested} - {'mri_msgs'})
    write(os.path.join(out, 'ros2', 'mri_msgs', 'package.xml'),
          PACKAGE_XML % '\n'.join('  <depend>%s</depend>' % d for d in deps))
    write(os.path.join(out, 'ros2', 'mri_msgs', 'CMakeLists.txt'),
          CMAKE % ('\n'.join('find_package(%s REQUIRED)' % d for d in deps),
                   '\n'.join('  "msg/%s.msg"' % n.split('/')[2] for n in ours), ' '.join(deps)))
    package_files = [('mri_msgs/package.xml', open(os.path.join(out, 'ros2', 'mri_msgs', 'package.xml')).read()),
                     ('mri_msgs/CMakeLists.txt', open(os.path.join(out, 'ros2', 'mri_msgs', 'CMakeLists.txt')).read())]
    package_files += [('mri_msgs/msg/%s.msg' % n.split('/')[2], messages[n].msg_text()) for n in ours]
    files_rows = '\n'.join('    {"%s",\n      %s},' % (path, cxx_string(text)) for path, text in package_files)
    rows = []
    for n in sorted(messages):
        m = messages[n]
        rows.append('    {"%s", "%s", "%s",\n      %s},' % (m.dds_name, n, type_hash(messages, n), cxx_string(schema(messages, n))))
    write(os.path.join(out, 'ros_types.cpp'), '''// Generated by idl/ros_interfaces.py from the IDL: do not edit.
#include "ros_types.hpp"

namespace mri::dds {

const std::vector<RosType>& ros_types() {
  static const std::vector<RosType> table = {
%s
  };
  return table;
}

const std::vector<std::pair<const char*, const char*>>& ros_package_files() {
  static const std::vector<std::pair<const char*, const char*>> files = {
%s
  };
  return files;
}

}  // namespace mri::dds
''' % ('\n'.join(rows), files_rows))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
