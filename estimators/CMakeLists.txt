# skyfix::estimators — the algorithms as plain libraries, no plugin glue.
skyfix_add_module(estimators
  SOURCES features/extractor.cc matching/matcher.cc geometry/robust_fit.cc fgm/fgm.cc
  PUBLIC_LIBS skyfix::core skyfix::sensors opencv_features2d opencv_calib3d opencv_flann)

if(SKYFIX_BUILD_TESTS)
  skyfix_add_test(estimators_test
    SOURCES fgm/fgm_test.cc features/extractor_test.cc
    LIBS skyfix::estimators
    LABELS unit)
  target_compile_definitions(estimators_test PRIVATE SKYFIX_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
