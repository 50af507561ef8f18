# skyfix::estimators — the algorithms as plain libraries, no plugin glue.
skyfix_add_module(estimators
  SOURCES features/extractor.cc features/feature_stage.cc matching/matcher.cc matching/matching_stages.cc geometry/robust_fit.cc geometry/a_contrario.cc geometry/gradient_alignment.cc geometry/single_match_fit.cc geometry/plane_pose.cc geometry/terrain_pose.cc fgm/fgm.cc
    localization/map_database.cc localization/tile_map.cc localization/global_index.cc localization/map_store.cc localization/tile_matcher.cc localization/draw.cc
    localization/naive_baseline.cc localization/evaluation.cc localization/ground_scale.cc localization/reference_views.cc
    odometry/klt_tracker.cc odometry/homography_odometry.cc odometry/anchored_odometry.cc odometry/naive_odometry.cc fusion/fusion_filter.cc evaluation/trajectory.cc
    evaluation/map_benchmark.cc georef/blur.cc georef/helmert.cc georef/footprint.cc georef/selection.cc georef/clock_offset.cc georef/yaw_check.cc georef/photo_pair.cc georef/image_chain.cc
    georef/georef_job.cc georef/photo_placement.cc swarm/formation.cc evaluation/formation.cc ground/triangulation.cc ground/track_filter.cc ground/frame_sync.cc ground/multiview.cc ground/multiview_job.cc ground/cage_dataset.cc ground/svr_mapper.cc ground/detection_sync.cc ground/blob_detector.cc ground/dnn_detector.cc evaluation/curve_alignment.cc evaluation/flight_report.cc
  PUBLIC_LIBS skyfix::core skyfix::sensors opencv_features2d opencv_calib3d opencv_flann opencv_video
  PRIVATE_LIBS SQLite::SQLite3 Ceres::ceres opencv_ml opencv_dnn)

if(SKYFIX_BUILD_TESTS)
  skyfix_add_test(estimators_test
    SOURCES fgm/fgm_test.cc features/extractor_test.cc localization/localization_test.cc localization/global_index_test.cc geometry/a_contrario_test.cc geometry/gradient_alignment_test.cc geometry/single_match_fit_test.cc geometry/plane_pose_test.cc geometry/terrain_pose_test.cc geometry/robust_fit_test.cc
      localization/ground_scale_test.cc localization/reference_views_test.cc
      odometry/odometry_test.cc odometry/anchored_odometry_test.cc fusion/fusion_test.cc evaluation/trajectory_test.cc evaluation/map_benchmark_test.cc
      georef/georef_test.cc georef/image_chain_test.cc swarm/formation_test.cc evaluation/formation_test.cc ground/triangulation_test.cc ground/track_filter_test.cc ground/detection_sync_test.cc ground/dnn_detector_test.cc
    LIBS skyfix::estimators SQLite::SQLite3
    LABELS unit
    # LeakSanitizer's exit scan (GCC 12 libsanitizer, glibc 2.36) crashes in this binary on a
    # stale dynamic-TLS entry ("Tracer caught signal 11", "DTLS ... at 0x3366-0x400004468"),
    # in some runs or all, depending on layout; use_tls=0 instead reports GDAL's per-thread
    # buffers as leaks. Leak checking is off here only; ASan and UBSan still check every access.
    SANITIZE_ENV "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  target_compile_definitions(estimators_test PRIVATE SKYFIX_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # Accuracy against ground truth on the synthetic world and the shared real data.
  skyfix_add_test(localization_accuracy_test
    SOURCES localization/accuracy_test.cc
    LIBS skyfix::estimators
    LABELS accuracy)
  target_compile_definitions(localization_accuracy_test PRIVATE SKYFIX_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # Direct georeferencing on the shared real photo sets (skipped when ../shared is absent).
  skyfix_add_test(georef_data_test
    SOURCES georef/georef_data_test.cc
    LIBS skyfix::estimators exiv2lib GDAL::GDAL
    LABELS accuracy)
  target_compile_definitions(georef_data_test PRIVATE SKYFIX_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # The ground tracker on simulations: multi-camera reconstruction, the SVR against
  # triangulation, the blob detector on rendered images (whole simulated runs: not under ASan).
  skyfix_add_test(ground_accuracy_test
    SOURCES ground/multiview_test.cc ground/svr_mapper_test.cc ground/blob_detector_test.cc
    LIBS skyfix::estimators
    LABELS accuracy)
  # Multi-camera reconstruction on drone-tracking dataset 3 (skipped when ../shared is absent).
  skyfix_add_test(ground_data_test
    SOURCES ground/multiview_data_test.cc
    LIBS skyfix::estimators
    LABELS accuracy)
  target_compile_definitions(ground_data_test PRIVATE SKYFIX_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
