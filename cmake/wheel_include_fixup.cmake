# Included into a package's project() via CMAKE_PROJECT_INCLUDE when building against the
# ros-jazzy-* wheels from PyPI (see Makefile). Those wheels export CMake targets whose
# INTERFACE_INCLUDE_DIRECTORIES name the Python and NumPy headers of the machine that built them
# (/opt/python/cp3XX-cp3XX/...). CMake refuses to generate with non-existent include paths, so at
# the end of the configure we replace exactly those two kinds of path by this interpreter's own
# headers. Any other missing path is left alone, so real errors still stop the build.
# On an ordinary ROS 2 install this file is not used.

if(NOT Python3_EXECUTABLE)
  message(FATAL_ERROR "wheel_include_fixup.cmake needs -DPython3_EXECUTABLE=<venv>/bin/python")
endif()

execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_paths()['include'])"
  OUTPUT_VARIABLE AMSLAM_PYTHON_INCLUDE OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
  OUTPUT_VARIABLE AMSLAM_NUMPY_INCLUDE OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)

function(amslam_fix_wheel_include_dirs)
  get_directory_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" IMPORTED_TARGETS)
  set(_count 0)
  foreach(_target IN LISTS _targets)
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs)
      continue()
    endif()
    set(_fixed "")
    set(_changed FALSE)
    foreach(_dir IN LISTS _dirs)
      if(NOT _dir MATCHES "^\\$<" AND NOT EXISTS "${_dir}")
        if(_dir MATCHES "/include/python3\\.[0-9]+$")
          set(_dir "${AMSLAM_PYTHON_INCLUDE}")
          set(_changed TRUE)
        elseif(_dir MATCHES "/site-packages/numpy/(_core|core)/include$")
          set(_dir "${AMSLAM_NUMPY_INCLUDE}")
          set(_changed TRUE)
        endif()
      endif()
      list(APPEND _fixed "${_dir}")
    endforeach()
    if(_changed)
      list(REMOVE_DUPLICATES _fixed)
      set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
      math(EXPR _count "${_count} + 1")
    endif()
  endforeach()
  message(STATUS "amslam: pointed ${_count} imported wheel targets at this Python's headers")
endfunction()

cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL amslam_fix_wheel_include_dirs)
