# One folder per process role; each folder's CMakeLists.txt builds its behaviour class as a
# library (testable without DDS where it can be) and a thin executable.
file(GLOB _coop_agents LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} *)
foreach(agent IN LISTS _coop_agents)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${agent} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${agent}/CMakeLists.txt)
    add_subdirectory(${agent})
  endif()
endforeach()
