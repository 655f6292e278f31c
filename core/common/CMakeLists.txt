# Header-only helpers every layer may use: status-message text (StrCat, Quoted), enum names, deadlines and
# cancellation (Termination), wall time for reports (SecondsSince), shipped data paths and port files, a
# portable hash (Fnv1a).
add_library(tandem_common INTERFACE)
target_include_directories(tandem_common INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_features(tandem_common INTERFACE cxx_std_20)
