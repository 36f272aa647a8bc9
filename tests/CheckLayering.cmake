# Checks that the library's folders depend on each other one way only: every
# `#include "vdbpaint/<folder>/..."` in a file under vdbpaint/ names its own folder or a folder of
# a lower layer. Layers, lowest first; folders of one layer do not include each other:
#   0 core                  errors, cameras, palette, atomic files
#   1 io                    RGB-D sequences, depth images, PLY files
#   2 scene                 the grids of a scene and their storage formats
#   3 fusion, render,       TSDF fusion; ray casting and the surface view; the surface
#     segment               over-segmentation
#   4 label, track          user labels, strokes, mean-field (the enclose gesture ray-casts);
#                           camera tracking against the fused model, trajectories
#   5 learn                 features, the forest, its predictions
#   6 eval, export, sample  evaluation, export, synthetic scenes
#   7 session, batch        the interactive painting session; batch manifests and done-records
# A folder missing from the table is a violation too: a new folder gets its layer here.
#
# Usage: cmake -DSOURCE_DIR=<repository root> -P CheckLayering.cmake
# Exits non-zero, naming each file and include at fault, when a rule is broken.

set(layers core=0 io=1 scene=2 fusion=3 render=3 segment=3 label=4 track=4 learn=5 eval=6 export=6 sample=6 session=7 batch=7)

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "CheckLayering.cmake: pass -DSOURCE_DIR=<repository root>")
endif()
foreach(entry IN LISTS layers)
  string(REPLACE "=" ";" pair "${entry}")
  list(GET pair 0 folder)
  list(GET pair 1 rank)
  set(layer_${folder} ${rank})
endforeach()

file(GLOB_RECURSE sources RELATIVE "${SOURCE_DIR}" "${SOURCE_DIR}/vdbpaint/*")
list(FILTER sources INCLUDE REGEX "\\.(h|hpp|cpp|cc|inl)$")
list(SORT sources)
set(violations 0)
foreach(file IN LISTS sources)
  string(REGEX MATCH "^vdbpaint/([^/]+)/" matched "${file}")
  set(from "${CMAKE_MATCH_1}")
  if(NOT matched OR NOT DEFINED layer_${from})
    message(SEND_ERROR "${file}: folder '${from}' has no layer in tests/CheckLayering.cmake")
    math(EXPR violations "${violations} + 1")
    continue()
  endif()
  file(STRINGS "${SOURCE_DIR}/${file}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*[\"<]vdbpaint/")
  foreach(include IN LISTS includes)
    string(REGEX MATCH "vdbpaint/([^/\">]+)/" matched "${include}")
    set(to "${CMAKE_MATCH_1}")
    if(to STREQUAL from)
      continue()
    endif()
    if(NOT matched OR NOT DEFINED layer_${to})
      set(problem "'${to}' has no layer")
    elseif(NOT layer_${to} LESS layer_${from})
      set(problem "${from} (layer ${layer_${from}}) may not include ${to} (layer ${layer_${to}})")
    else()
      continue()
    endif()
    string(STRIP "${include}" include)
    message(SEND_ERROR "${file}: ${include}: ${problem}")
    math(EXPR violations "${violations} + 1")
  endforeach()
endforeach()

list(LENGTH sources checked)
if(violations GREATER 0)
  message(FATAL_ERROR "layering: ${violations} violation(s) in ${checked} files under vdbpaint/")
endif()
message(STATUS "layering: ${checked} files under vdbpaint/ follow the layers")
