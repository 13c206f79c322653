# libFuzzer targets: fuzz_<name> from <name>_fuzz.cc, run by tools/fuzz.sh
# with the seed corpus in corpus/<name>.
function(slamdb_fuzzer name lib)
  add_executable(fuzz_${name} ${name}_fuzz.cc)
  target_link_libraries(fuzz_${name} PRIVATE ${lib})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endfunction()
slamdb_fuzzer(blob slamdb_db)
slamdb_fuzzer(yaml slamdb_util)
slamdb_fuzzer(dataset slamdb_io)
