# Find the individual OpenCV module packages (libopencv-<module>-dev) without the libopencv-dev
# metapackage, which is the only one that ships OpenCVConfig.cmake and pulls in GUI/VTK.
# Produces imported targets VioOpenCV::<module> with SYSTEM include directories.
find_path(VioOpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
set(_vio_cv_required VioOpenCV_INCLUDE_DIR)
foreach(_m IN LISTS VioOpenCV_FIND_COMPONENTS)
  find_library(VioOpenCV_${_m}_LIBRARY NAMES opencv_${_m})
  list(APPEND _vio_cv_required VioOpenCV_${_m}_LIBRARY)
  if(VioOpenCV_${_m}_LIBRARY AND VioOpenCV_INCLUDE_DIR)
    set(VioOpenCV_${_m}_FOUND TRUE)
  endif()
endforeach()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(VioOpenCV REQUIRED_VARS ${_vio_cv_required} HANDLE_COMPONENTS)
if(VioOpenCV_FOUND)
  foreach(_m IN LISTS VioOpenCV_FIND_COMPONENTS)
    if(NOT TARGET VioOpenCV::${_m})
      add_library(VioOpenCV::${_m} UNKNOWN IMPORTED)
      set_target_properties(VioOpenCV::${_m} PROPERTIES
        IMPORTED_LOCATION "${VioOpenCV_${_m}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${VioOpenCV_INCLUDE_DIR}"
        INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${VioOpenCV_INCLUDE_DIR}")
    endif()
  endforeach()
endif()
