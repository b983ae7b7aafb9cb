add_library(mrfluid_fmm
  tree.cpp interaction_lists.cpp expansions.cpp p2p.cpp direct_sum.cpp parameters.cpp)
add_library(mrfluid::fmm ALIAS mrfluid_fmm)
set_target_properties(mrfluid_fmm PROPERTIES EXPORT_NAME fmm OUTPUT_NAME mrfluid_fmm)
target_include_directories(mrfluid_fmm PUBLIC $<BUILD_INTERFACE:${MRFLUID_INCLUDE_DIR}>
                                              $<INSTALL_INTERFACE:include>)
target_link_libraries(mrfluid_fmm PUBLIC TBB::tbb PRIVATE TBB::tbbmalloc $<BUILD_INTERFACE:mrfluid_settings>)
target_compile_features(mrfluid_fmm PUBLIC cxx_std_20)
mrfluid_fast_kernels(p2p.cpp expansions.cpp)
mrfluid_install_module(mrfluid_fmm fmm)
