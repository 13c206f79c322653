# Wiring for the tools: command-line plumbing and each tool's main logic
# (tools/<name>.cc only calls Run<Name>(argc, argv) from here).
add_library(slamdb_app
  cli.cc
  config.cc
)
foreach(src eval_tool synth_tool perturb_tool db_bench_tool)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${src}.cc)
    target_sources(slamdb_app PRIVATE ${src}.cc)
  endif()
endforeach()
target_include_directories(slamdb_app PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_app PUBLIC slamdb_util)
foreach(layer slamdb_db slamdb_io slamdb_eval slamdb_synth)
  if(TARGET ${layer})
    target_link_libraries(slamdb_app PUBLIC ${layer})
  endif()
endforeach()

slamdb_add_test(app_test
  SOURCES config_test.cc
  LIBS slamdb_app)
