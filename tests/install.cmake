# cmake --install works: the installed tools run on the installed sample
# without the source or build tree (tools/install_check.sh).
add_test(NAME install_works COMMAND bash ${PROJECT_SOURCE_DIR}/tools/install_check.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install_works PROPERTIES LABELS integration)
