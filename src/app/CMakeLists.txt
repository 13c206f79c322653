# Wiring for the tools: command-line plumbing and each tool's main logic.
add_library(slamdb_app
  cli.cc
)
target_include_directories(slamdb_app PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(slamdb_app PUBLIC slamdb_util)
foreach(layer slamdb_db slamdb_io slamdb_eval slamdb_synth)
  if(TARGET ${layer})
    target_link_libraries(slamdb_app PUBLIC ${layer})
  endif()
endforeach()
