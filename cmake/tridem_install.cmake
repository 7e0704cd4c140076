# Installation: headers, libraries and a CMake package, so that an outside project can
#   find_package(tridem CONFIG REQUIRED)  and  target_link_libraries(app PRIVATE tridem::tridem)
include(CMakePackageConfigHelpers)

install(DIRECTORY include/tridem DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/tridem/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tridem)
install(TARGETS tridem tridem_math tridem_geometry tridem_io tridem_collision tridem_contact
                tridem_dynamics tridem_world tridem_output tridem_scene
        EXPORT tridemTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(TRIDEM_BUILD_APPS)
  install(TARGETS tridem_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(EXPORT tridemTargets NAMESPACE tridem::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tridem)
configure_package_config_file(cmake/tridemConfig.cmake.in
  ${PROJECT_BINARY_DIR}/tridemConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tridem)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tridemConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/tridemConfig.cmake ${PROJECT_BINARY_DIR}/tridemConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tridem)
