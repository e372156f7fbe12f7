# tf2_msgs/msg/TFMessage of ros2/geometry2, built like ros2_pkgs/vbi_interfaces (see there).
cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

# Built by pip (scikit-build-core) into a virtual environment that holds the ROS 2 wheels, there is
# no sourced ROS setup: point ament at the interpreter's prefix, where the wheels put share/.
if(NOT DEFINED ENV{AMENT_PREFIX_PATH})
  find_program(_vbi_python NAMES python3 python HINTS "${Python3_EXECUTABLE}" "${Python_EXECUTABLE}")
  if(Python3_EXECUTABLE)
    set(_vbi_python "${Python3_EXECUTABLE}")
  endif()
  execute_process(COMMAND "${_vbi_python}" -c "import sys; print(sys.prefix)"
    OUTPUT_VARIABLE _vbi_prefix OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(ENV{AMENT_PREFIX_PATH} "${_vbi_prefix}")
  list(APPEND CMAKE_PREFIX_PATH "${_vbi_prefix}")
  message(STATUS "AMENT_PREFIX_PATH unset: using the Python prefix ${_vbi_prefix}")
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# The ROS 2 wheels from PyPI export targets whose INTERFACE_INCLUDE_DIRECTORIES still name the
# wheel build host's prefix (/opt/python/...). That folder does not exist here and CMake refuses
# imported targets with missing include dirs, so drop those entries. A regular ROS install has
# none, and this loop then changes nothing.
foreach(_pkg builtin_interfaces std_msgs geometry_msgs)
  foreach(_suffix
      __rosidl_generator_c __rosidl_generator_cpp __rosidl_generator_py
      __rosidl_typesupport_c __rosidl_typesupport_cpp
      __rosidl_typesupport_fastrtps_c __rosidl_typesupport_fastrtps_cpp
      __rosidl_typesupport_introspection_c __rosidl_typesupport_introspection_cpp)
    set(_target "${_pkg}::${_pkg}${_suffix}")
    if(TARGET ${_target})
      get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
      if(_dirs)
        list(FILTER _dirs EXCLUDE REGEX "^/opt/python")
        set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_dirs}")
      endif()
    endif()
  endforeach()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
