# slamdb_eval end to end: the built tool on the real ground truths
# (SLAMDB_SHARED_DATA_DIR) and on a database written through the db API.
if(TARGET slamdb_eval_tool)
  set(_eval_test_libs slamdb_eval)
  if(TARGET slamdb_db)
    list(APPEND _eval_test_libs slamdb_db)
  endif()
  slamdb_add_test(eval_tool_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/eval_tool_test.cc
    LIBS ${_eval_test_libs})
  if(TARGET eval_tool_test)
    add_dependencies(eval_tool_test slamdb_eval_tool)
    if(TARGET slamdb_db)
      target_compile_definitions(eval_tool_test PRIVATE SLAMDB_EVAL_TEST_WITH_DB=1)
    endif()
  endif()
endif()
