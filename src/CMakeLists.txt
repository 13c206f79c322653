# One library target per layer; a layer links only to the layers below it.
#   util -> geometry -> features -> scene -> db -> estimators -> io -> eval / synth -> app
foreach(layer util geometry features scene db estimators io eval synth app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
