# Internal settings target: warnings and sanitizers for mrfluid's own code only
# (Taskflow style). Never exported, never forced on a consumer.
add_library(mrfluid_settings INTERFACE)
target_compile_options(mrfluid_settings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(MRFLUID_NATIVE)
  target_compile_options(mrfluid_settings INTERFACE -march=native)
endif()
if(MRFLUID_SANITIZE)
  # -fno-sanitize=vptr: oneTBB 2021.8's flow graph (graph_task::destruct_and_deallocate in
  # detail/_flow_graph_impl.h) static_casts a task to its derived type after running its
  # destructor, which the vptr check reports inside TBB's own header on every task. All
  # other UBSan checks stay on and fatal.
  target_compile_options(mrfluid_settings INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr
                                                    -fno-omit-frame-pointer
                                                    -fno-sanitize-recover=undefined)
  target_link_options(mrfluid_settings INTERFACE -fsanitize=address,undefined)
endif()
if(MRFLUID_TSAN)
  target_compile_options(mrfluid_settings INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(mrfluid_settings INTERFACE -fsanitize=thread)
endif()

# Hot kernels (near-field sums, expansions) are compiled with value-safe vectorisation
# flags: no errno from log(), so loops over logs vectorise through glibc's libmvec.
# -ffast-math is applied per source file with mrfluid_fast_kernels(); it is a compile
# flag only, never a link flag, so crtfastmath (which flips FTZ/DAZ for the whole host
# process) is never linked.
function(mrfluid_fast_kernels)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-ffast-math;-fopenmp-simd")
endfunction()
