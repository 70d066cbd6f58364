add_library(texkit_cli STATIC cli.c)
target_link_libraries(texkit_cli PUBLIC texkit::texkit)
target_include_directories(texkit_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

foreach(tool texconv texmip)
  add_executable(${tool} ${tool}.c)
  target_link_libraries(${tool} PRIVATE texkit_cli)
  install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
