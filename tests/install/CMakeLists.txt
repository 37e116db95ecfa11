# A program of its own against an installed shadelab (tools/check_install.sh configures it
# with CMAKE_PREFIX_PATH set to the install prefix). At configure time it checks that
# asking for the pipeline loads the pipeline alone and that nothing it links names Embree,
# OpenImageIO or Assimp; building it compiles every installed header on its own (each
# includes what it uses) and links a program of the pipeline alone.
cmake_minimum_required(VERSION 3.25)
project(shadelab_install_check LANGUAGES CXX)

find_package(shadelab 0.1 CONFIG REQUIRED COMPONENTS pipeline)
foreach(other shaders mesh scene crosscheck)
  if(TARGET shadelab::${other})
    message(FATAL_ERROR "find_package(shadelab COMPONENTS pipeline) also loaded shadelab::${other}")
  endif()
endforeach()

# Every library shadelab::pipeline brings, however indirectly.
set(pending shadelab::pipeline)
set(seen "")
while(pending)
  list(POP_FRONT pending target)
  if(target IN_LIST seen)
    continue()
  endif()
  list(APPEND seen ${target})
  if(TARGET ${target})
    get_target_property(links ${target} INTERFACE_LINK_LIBRARIES)
    if(links)
      foreach(link IN LISTS links)
        string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" link "${link}")
        list(APPEND pending ${link})
      endforeach()
    endif()
  endif()
endwhile()
message(STATUS "shadelab::pipeline links: ${seen}")
foreach(library IN LISTS seen)
  if(library MATCHES "embree|OpenImageIO|OIIO|assimp")
    message(FATAL_ERROR "shadelab::pipeline drags in ${library}")
  endif()
endforeach()

add_executable(pipeline_only pipeline_only.cpp)
target_link_libraries(pipeline_only PRIVATE shadelab::pipeline)

# Now everything, for the headers of every component.
find_package(shadelab 0.1 CONFIG REQUIRED)
file(GLOB_RECURSE headers RELATIVE ${SHADELAB_INCLUDE_DIR} ${SHADELAB_INCLUDE_DIR}/shadelab/*.h)
list(LENGTH headers count)
if(count LESS 30)
  message(FATAL_ERROR "only ${count} headers under ${SHADELAB_INCLUDE_DIR}/shadelab")
endif()
set(sources "")
foreach(header IN LISTS headers)
  string(MAKE_C_IDENTIFIER ${header} name)
  set(source ${CMAKE_CURRENT_BINARY_DIR}/headers/${name}.cpp)
  file(WRITE ${source} "#include <${header}>\n")
  list(APPEND sources ${source})
endforeach()
add_library(each_header_alone OBJECT ${sources})
target_link_libraries(each_header_alone PRIVATE shadelab::pipeline shadelab::shaders shadelab::mesh
                      shadelab::scene shadelab::crosscheck)
message(STATUS "compiling ${count} installed headers one by one")
