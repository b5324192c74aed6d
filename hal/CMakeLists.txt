# hal: CAN bus interface, clocks and tickers, and their backends. Uses nothing of ours.
add_library(hip_hal INTERFACE)
target_include_directories(hip_hal INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_features(hip_hal INTERFACE cxx_std_20)
