# bvhtok_module(NAME SOURCES...): the library target bvhtok_NAME (alias and exported name bvhtok::NAME)
# with its public headers in NAME/include, installed with the package.
function(bvhtok_module name)
  add_library(bvhtok_${name} ${ARGN})
  add_library(bvhtok::${name} ALIAS bvhtok_${name})
  set_target_properties(bvhtok_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME bvhtok_${name})
  target_include_directories(bvhtok_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS bvhtok_${name} EXPORT bvhtokTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
