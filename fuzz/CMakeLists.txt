# Fuzz targets (docs/reliability.md, "Fuzzing"). Each target is built two ways:
#   the normal build (tests on): <name>_fuzz_replay, a ctest test (label unit) that runs the
#     target over its seed corpus fuzz/corpus/<name> and the inputs that once made it fail,
#     fuzz/regressions/<name>: any compiler, no libFuzzer;
#   SKYFIX_FUZZ=ON (clang, `make fuzz`): <name>_fuzz, a libFuzzer binary, every library
#     instrumented for coverage and built with ASan and UBSan.
set(SKYFIX_FUZZ_TARGETS config csv ulog photo_metadata nmea link tile_db mavlink dataflash)
set(fuzz_libs_config skyfix::core)
set(fuzz_libs_csv skyfix::sensors)
set(fuzz_libs_ulog skyfix::sensors)
set(fuzz_libs_photo_metadata skyfix::sensors)
set(fuzz_libs_nmea skyfix::sensors)
set(fuzz_libs_link skyfix::sensors)
set(fuzz_libs_tile_db skyfix::estimators)
set(fuzz_libs_mavlink skyfix::sensors)
set(fuzz_libs_dataflash skyfix::sensors)

foreach(t ${SKYFIX_FUZZ_TARGETS})
  if(SKYFIX_FUZZ)
    add_executable(${t}_fuzz ${t}_fuzz.cc)
    target_link_libraries(${t}_fuzz PRIVATE ${fuzz_libs_${t}})
    target_link_options(${t}_fuzz PRIVATE -fsanitize=fuzzer)
    list(APPEND fuzz_binaries ${t}_fuzz)
  else()
    add_executable(${t}_fuzz_replay ${t}_fuzz.cc fuzz_replay.cc)
    target_link_libraries(${t}_fuzz_replay PRIVATE ${fuzz_libs_${t}})
    add_test(NAME Fuzz.${t}.ReplaysItsCorpusAndRegressions
      COMMAND ${t}_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    set_tests_properties(Fuzz.${t}.ReplaysItsCorpusAndRegressions PROPERTIES LABELS unit TIMEOUT 300)
  endif()
endforeach()
if(SKYFIX_FUZZ)
  add_custom_target(skyfix_fuzz DEPENDS ${fuzz_binaries})
endif()
if(NOT SKYFIX_FUZZ)
  # Writes the binary seeds of fuzz/corpus (datagrams, a ULog, a photo with EXIF and XMP).
  add_executable(fuzz_make_seeds make_seeds.cc)
  target_link_libraries(fuzz_make_seeds PRIVATE skyfix::sensors exiv2lib opencv_imgcodecs)
endif()
