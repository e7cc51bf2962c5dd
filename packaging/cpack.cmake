# The .deb (Debian 12): `cpack -G DEB` in a build folder gives dc3dcd_<version>_amd64.deb with
# bin/dc3dcd, bin/dc3dcd-studio, lib/dc3dcd/*.so (the CLI's network and render modules),
# share/dc3dcd/{presets,kernels,schemas}, the desktop entry, its icon and the AppStream metainfo.
# Dependencies are Debian's runtime packages (no -dev), those of `ldd` on the installed binaries.
if(DC3DCD_BUILD_UI)
  install(FILES ${CMAKE_CURRENT_LIST_DIR}/desktop/dc3dcd-studio.desktop DESTINATION share/applications)
  install(FILES ${CMAKE_CURRENT_LIST_DIR}/desktop/dc3dcd-studio.svg DESTINATION share/icons/hicolor/scalable/apps)
  install(FILES ${CMAKE_CURRENT_LIST_DIR}/desktop/org.dc3dcd.studio.metainfo.xml DESTINATION share/metainfo)
endif()

set(CPACK_PACKAGE_NAME dc3dcd)
set(CPACK_PACKAGE_VENDOR "dc3dcd")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
# Checked with `dpkg-deb -I` (control) and `dpkg-deb -c` (files); the CLI alone:
#   cpack -G DEB -D "CPACK_INSTALL_CMAKE_PROJECTS=$PWD;dc3dcd;cli;/"
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "dc3dcd maintainers <dc3dcd@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION " Finds and names changes between two airborne LiDAR epochs without labelled data: the dc3dcd
 command line (LAS/PLY/XYZ tools, c2c/M3C2 distances, k-means baseline, DC3DCD training and
 prediction, change maps) and, with the UI, the dc3dcd-studio desktop tool.")
set(deps "libc6, libstdc++6, libgcc-s1, libgomp1, libopenblas0-pthread | libopenblas0, libtorch1.13")
set(pcl_linked FALSE)
if(TARGET dc3dcd_registration)  # epoch registration links PCL when it was found
  get_target_property(libs dc3dcd_registration LINK_LIBRARIES)
  string(FIND "${libs}" "libpcl_" at)
  if(at GREATER -1)
    set(pcl_linked TRUE)
  endif()
endif()
if(pcl_linked)
  string(APPEND deps ", libpcl-common1.13, libpcl-kdtree1.13, libpcl-search1.13, libpcl-octree1.13"
    ", libpcl-sample-consensus1.13, libpcl-features1.13, libpcl-registration1.13, libpcl-filters1.13")
endif()
# Debian names a library's package by its soname: libopencv_ml.so.406 -> libopencv-ml406.
function(dc3dcd_soname_package out library stem package)
  file(GLOB sonames "${library}.[0-9]*")
  set(found "")
  foreach(f ${sonames})
    if(f MATCHES "${stem}\\.so\\.([0-9]+)$")
      set(found "${package}${CMAKE_MATCH_1}")
    endif()
  endforeach()
  if(NOT found)
    message(FATAL_ERROR "cpack: no ${stem}.so.<soname> beside ${library}")
  endif()
  set(${out} ${found} PARENT_SCOPE)
endfunction()
if(TARGET dc3dcd-forest)  # the random forest's module links OpenCV's ml (and core) library
  dc3dcd_soname_package(ml_package "${DC3DCD_OPENCV_ML_LIBRARY}" libopencv_ml libopencv-ml)
  string(APPEND deps ", ${ml_package}, zlib1g")
endif()
if(TARGET dc3dcd-gdal)  # the GeoTIFF module links libgdal
  dc3dcd_soname_package(gdal_package "${GDAL_LIBRARY}" libgdal libgdal)
  string(APPEND deps ", ${gdal_package}")
endif()
if(DC3DCD_BUILD_UI)
  string(APPEND deps ", libqt5core5a, libqt5gui5, libqt5widgets5, libqt5concurrent5, libvtk9.1, libvtk9.1-qt")
  set(CPACK_DEBIAN_PACKAGE_SUGGESTS "xvfb, xauth")  # dc3dcd render on a machine without a display
endif()
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${deps}")
include(CPack)
