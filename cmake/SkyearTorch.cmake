# LibTorch helpers. Torch headers cost ~30 s per translation unit here, so only the
# files that need torch include it, and they share one precompiled header.
# Debian's TorchConfig sets TORCH_CXX_FLAGS (the ABI flag) and TORCH_LIBRARIES.

add_library(skyear_torch_pch OBJECT ${CMAKE_CURRENT_LIST_DIR}/torch_pch.cpp)
target_link_libraries(skyear_torch_pch PUBLIC ${TORCH_LIBRARIES})
target_precompile_headers(skyear_torch_pch PUBLIC <torch/torch.h>)

# skyear_torch_sources(<target> <file>...): the listed files use the shared torch PCH;
# every other source of the target skips it.
function(skyear_torch_sources target)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
  target_precompile_headers(${target} REUSE_FROM skyear_torch_pch)
  get_target_property(all_sources ${target} SOURCES)
  foreach(src IN LISTS all_sources)
    get_filename_component(name ${src} NAME)
    set(uses_torch OFF)
    foreach(torch_src IN LISTS ARGN)
      get_filename_component(torch_name ${torch_src} NAME)
      if(name STREQUAL torch_name)
        set(uses_torch ON)
      endif()
    endforeach()
    if(NOT uses_torch)
      set_source_files_properties(${src} TARGET_DIRECTORY ${target} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
    endif()
  endforeach()
endfunction()
