# Deployment: the board installation and its systemd units.
add_test(NAME deploy.install_and_units COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${CMAKE_BINARY_DIR})
set_tests_properties(deploy.install_and_units PROPERTIES LABELS deploy TIMEOUT 120 ENVIRONMENT "MRI_DOMAIN_ID=178")
add_test(NAME deploy.compose_matches_the_launch_file COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_compose.sh ${CMAKE_BINARY_DIR})
set_tests_properties(deploy.compose_matches_the_launch_file PROPERTIES LABELS deploy TIMEOUT 60)
add_test(NAME deploy.every_topic_has_a_publish_permission COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_permissions.sh)
set_tests_properties(deploy.every_topic_has_a_publish_permission PROPERTIES LABELS deploy TIMEOUT 30)
