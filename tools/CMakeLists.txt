# Thin main()s; the work is in src/app. A layer library may own the plain name
# (slamdb_eval, slamdb_synth), so the executable target is <name>_tool and the
# binary it builds is build/tools/<name>.
function(slamdb_tool name)
  add_executable(${name}_tool ${name}.cc)
  set_target_properties(${name}_tool PROPERTIES OUTPUT_NAME ${name})
  target_link_libraries(${name}_tool PRIVATE slamdb_app)
  install(TARGETS ${name}_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

slamdb_tool(slamdb_bench)
slamdb_tool(slamdb_calibrate)
slamdb_tool(slamdb_colmap_check)
slamdb_tool(slamdb_compose)
slamdb_tool(slamdb_db_bench)
slamdb_tool(slamdb_eval)
slamdb_tool(slamdb_matrix)
slamdb_tool(slamdb_export_colmap)
slamdb_tool(slamdb_perturb)
slamdb_tool(slamdb_recover)
slamdb_tool(slamdb_report)
slamdb_tool(slamdb_run)
slamdb_tool(slamdb_synth)
slamdb_tool(slamdb_vocab)
