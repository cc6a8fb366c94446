# Checks the module layering of ARCHITECTURE.md: every .hpp/.cpp under a module folder may include
# (with #include "bvhtok/<module>/...") only headers of its own module and of the modules it depends on.
# Fails with every offending file:line and include. System includes (<...>) and local includes that do
# not start with "bvhtok/" (such as "section_file.hpp") are not checked.
#
# Usage (script mode):  cmake -DSOURCE_DIR=<repository root> -P cmake/check_layers.cmake
# The build runs it as the target check_layers (top-level CMakeLists.txt); tests/check_layers_test.sh tests it.
cmake_minimum_required(VERSION 3.20)

if(NOT DEFINED SOURCE_DIR OR SOURCE_DIR STREQUAL "")
  message(FATAL_ERROR "check_layers: usage: cmake -DSOURCE_DIR=<repository root> -P check_layers.cmake")
endif()
get_filename_component(SOURCE_DIR "${SOURCE_DIR}" ABSOLUTE)
if(NOT IS_DIRECTORY "${SOURCE_DIR}")
  message(FATAL_ERROR "check_layers: SOURCE_DIR '${SOURCE_DIR}' is not a directory")
endif()

# The modules, bottom first, and what each may include besides itself (keep in step with ARCHITECTURE.md).
set(_modules base skeleton interchange audio motion preview video webplayer metrics plugins pipeline torch_support codec prior cli)
set(_allowed_base)
set(_allowed_skeleton base)
set(_allowed_interchange skeleton base)
set(_allowed_audio base)
set(_allowed_motion skeleton audio base)
set(_allowed_preview skeleton motion base)
set(_allowed_video preview interchange motion skeleton audio base)
set(_allowed_webplayer interchange motion skeleton audio base)
set(_allowed_metrics skeleton motion audio base)
set(_allowed_plugins base)
set(_allowed_pipeline plugins preview metrics motion skeleton audio base)
set(_allowed_torch_support plugins base)
set(_allowed_codec plugins torch_support skeleton base)
set(_allowed_prior plugins torch_support base)
set(_allowed_cli pipeline plugins preview video webplayer metrics motion interchange skeleton audio base)
# plugins/examples holds plugins (built against the installed package): a layer of its own above plugins.
set(_allowed_plugins_examples plugins base)

# A line that includes a bvhtok header: `#include "bvhtok/<module>/..."` (the leading newline anchors it
# at the start of a line; the content is read with a newline prepended so line 1 matches too).
set(_include_regex "\n[ \t]*#[ \t]*include[ \t]*\"bvhtok/([A-Za-z0-9_.-]*)/[^\";\n]*\"")

set(_violations)
set(_files_checked 0)
foreach(_module IN LISTS _modules)
  set(_dir "${SOURCE_DIR}/${_module}")
  if(NOT IS_DIRECTORY "${_dir}")
    continue()
  endif()
  file(GLOB_RECURSE _files LIST_DIRECTORIES false "${_dir}/*.hpp" "${_dir}/*.cpp")
  list(SORT _files)
  foreach(_file IN LISTS _files)
    file(RELATIVE_PATH _rel "${SOURCE_DIR}" "${_file}")
    # The layer this file belongs to: its module, or plugins/examples.
    set(_layer "${_module}")
    set(_key "${_module}")
    if(_module STREQUAL "plugins" AND _rel MATCHES "^plugins/examples/")
      set(_layer "plugins/examples")
      set(_key "plugins_examples")
    endif()
    set(_allowed ${_allowed_${_key}})
    math(EXPR _files_checked "${_files_checked} + 1")

    file(READ "${_file}" _content)
    set(_content "\n${_content}")
    string(REGEX MATCHALL "${_include_regex}" _includes "${_content}")
    if(NOT _includes)
      continue()
    endif()

    # Walk the include lines in order, counting newlines to know each one's line number.
    set(_rest "${_content}")
    set(_line 0)
    foreach(_include IN LISTS _includes)
      string(FIND "${_rest}" "${_include}" _pos)
      math(EXPR _upto "${_pos} + 1")
      string(SUBSTRING "${_rest}" 0 ${_upto} _before)
      string(REGEX MATCHALL "\n" _newlines "${_before}")
      list(LENGTH _newlines _count)
      math(EXPR _line "${_line} + ${_count}")
      string(SUBSTRING "${_rest}" ${_upto} -1 _rest)

      string(REGEX MATCH "bvhtok/([A-Za-z0-9_.-]*)/" _ignored "${_include}")
      set(_target "${CMAKE_MATCH_1}")
      if(_target STREQUAL _module)
        continue()
      endif()
      list(FIND _allowed "${_target}" _found)
      if(NOT _found EQUAL -1)
        continue()
      endif()
      string(STRIP "${_include}" _text)
      set(_may ${_allowed})
      if(NOT _layer STREQUAL "plugins/examples")
        list(PREPEND _may "${_module}")
      endif()
      list(JOIN _may ", " _why)
      set(_why "${_layer} may include only ${_why}")
      list(FIND _modules "${_target}" _known)
      if(_known EQUAL -1)
        set(_why "'${_target}' is not a module, ${_why}")
      endif()
      list(APPEND _violations "  ${_rel}:${_line}: ${_text}   (${_why})")
    endforeach()
  endforeach()
endforeach()

if(_violations)
  list(LENGTH _violations _n)
  list(JOIN _violations "\n" _report)
  message(FATAL_ERROR
    "check_layers: ${_n} include(s) break the module layering (ARCHITECTURE.md: dependencies point down; "
    "a module includes only headers of modules it depends on):\n${_report}\n")
endif()
message(STATUS "check_layers: ${_files_checked} files, every bvhtok include points down")
