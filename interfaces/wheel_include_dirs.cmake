# Shared by the interface packages of this folder (include()d after
# rosidl_generate_interfaces): the include-directory repair the PyPI wheels need.
#
# The message wheels were built under a manylinux prefix, and their exported
# <pkg>__rosidl_generator_py targets still name its Python and numpy include directories
# (/opt/python/...), which exist on no user's machine: CMake's generate step rejects an
# imported target with a non-existent include directory. Keep only the directories that
# exist (this build's own Python and numpy headers come from rosidl_generator_py's
# find_package(Python3 ... NumPy) against the venv's interpreter). Include it
# after rosidl_generate_interfaces, so that every target its find_package calls import is
# covered.
get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _imported)
  if(_target MATCHES "__rosidl_generator_py$")
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(_dirs)
      set(_existing "")
      foreach(_dir IN LISTS _dirs)
        if(EXISTS "${_dir}" OR _dir MATCHES "^\\$<")
          list(APPEND _existing "${_dir}")
        endif()
      endforeach()
      set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_existing}")
    endif()
  endif()
endforeach()
