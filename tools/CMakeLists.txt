# Thin main()s; the work is in src/app.
function(slamdb_tool name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE slamdb_app)
endfunction()

foreach(tool slamdb_eval slamdb_synth slamdb_perturb slamdb_db_bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}.cc)
    slamdb_tool(${tool})
  endif()
endforeach()
