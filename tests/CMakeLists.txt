# Integration tests: whole tools on synthetic and real (../shared/data) data.
# Each area keeps its tests in its own file.
foreach(area db io eval synth)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${area}.cmake)
  endif()
endforeach()
