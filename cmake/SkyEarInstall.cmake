# `cmake --install <build> --prefix <dir>`: the onboard runtime as a CMake package.
#   <dir>/include/skyear/{core,audio,frontend,runtime}/*.h  (included as "runtime/sentinel.h")
#   <dir>/lib/libskyear_{core,audio,frontend,runtime}.a
#   <dir>/lib/cmake/SkyEar/SkyEarConfig.cmake (+ version file, exported targets)
#   <dir>/bin/skyear-onboard
# find_package(SkyEar) gives SkyEar::runtime, which brings LibTorch (for the exported
# model), the audio and frontend code, and nothing of training, calibration, HDF5 or Gloo.
# Only the runtime and what it links are installed; the training toolkit stays in the tree.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SKYEAR_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/SkyEar)
set_target_properties(skyear_core PROPERTIES EXPORT_NAME core)
set_target_properties(skyear_audio PROPERTIES EXPORT_NAME audio)
set_target_properties(skyear_frontend PROPERTIES EXPORT_NAME frontend)

install(TARGETS skyear_core skyear_audio skyear_frontend skyear_runtime EXPORT SkyEarTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/skyear)
install(TARGETS skyear-onboard RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir core audio frontend runtime)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/skyear/${dir}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${CMAKE_BINARY_DIR}/generated/skyear/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/skyear/skyear)
install(EXPORT SkyEarTargets NAMESPACE SkyEar:: DESTINATION ${SKYEAR_INSTALL_CMAKEDIR})

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/SkyEarConfig.cmake.in ${CMAKE_BINARY_DIR}/SkyEarConfig.cmake
                              INSTALL_DESTINATION ${SKYEAR_INSTALL_CMAKEDIR})
# An archive's metadata names the toolkit version; a minor version may change the format.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/SkyEarConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/SkyEarConfig.cmake ${CMAKE_BINARY_DIR}/SkyEarConfigVersion.cmake
        DESTINATION ${SKYEAR_INSTALL_CMAKEDIR})
