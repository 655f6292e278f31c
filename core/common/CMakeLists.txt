# Header-only helpers every layer may use: status-message text (StrCat, Quoted), enum names, deadlines and
# cancellation (Termination), wall time for reports (SecondsSince), shipped data paths and port files, a
# portable hash (Fnv1a).
add_library(tandem_common INTERFACE)
tandem_own_headers(tandem_common)
target_compile_features(tandem_common INTERFACE cxx_std_20)
