add_library(mrfluid_engine scheduler.cpp task_graph.cpp fmm_evaluator.cpp serial_worker.cpp
                           detail/buffer.cpp memory.cpp)
add_library(mrfluid::engine ALIAS mrfluid_engine)
set_target_properties(mrfluid_engine PROPERTIES EXPORT_NAME engine OUTPUT_NAME mrfluid_engine)
target_include_directories(mrfluid_engine PUBLIC $<BUILD_INTERFACE:${MRFLUID_INCLUDE_DIR}>
                                                 $<INSTALL_INTERFACE:include>)
target_link_libraries(mrfluid_engine PUBLIC mrfluid::fmm PRIVATE TBB::tbb
                      $<BUILD_INTERFACE:mrfluid_settings>)
mrfluid_install_module(mrfluid_engine engine)
