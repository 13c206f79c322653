# The lock annotations are real: clang's -Wthread-safety accepts the guarded
# use of util/mutex.h and refuses an unguarded read and an unlocked wait.
# Needs clang++ (tools/install_deps.sh installs it for the fuzz build).
find_program(SLAMDB_CLANGXX clang++)
if(SLAMDB_CLANGXX)
  set(_ts_cmd ${SLAMDB_CLANGXX} -std=c++17 -fsyntax-only -Wthread-safety -Werror=thread-safety
      -I${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/thread_safety/guarded.cc)
  add_test(NAME thread_safety_guarded_compiles COMMAND ${_ts_cmd})
  add_test(NAME thread_safety_unguarded_read_refused COMMAND ${_ts_cmd} -DUNGUARDED)
  add_test(NAME thread_safety_unlocked_wait_refused COMMAND ${_ts_cmd} -DWAIT_UNLOCKED)
  # Passes only on the analysis's own error, not on any failure to compile.
  set_tests_properties(thread_safety_unguarded_read_refused PROPERTIES
                       PASS_REGULAR_EXPRESSION "reading variable 'count_' requires holding mutex")
  set_tests_properties(thread_safety_unlocked_wait_refused PROPERTIES
                       PASS_REGULAR_EXPRESSION "calling function 'Wait' requires holding mutex")
  set_tests_properties(thread_safety_guarded_compiles thread_safety_unguarded_read_refused
                       thread_safety_unlocked_wait_refused PROPERTIES LABELS unit)
endif()
