# Plugin libraries for the engine's tests. Each bad one gets a directory of its own so that
# it is only ever loaded by the test that asks for it.
skyfix_add_plugin(testkit SOURCES testkit.cc OUTPUT_DIR ${SKYFIX_TEST_PLUGIN_DIR}/good NO_STATIC)
skyfix_add_plugin(duplicate SOURCES duplicate.cc OUTPUT_DIR ${SKYFIX_TEST_PLUGIN_DIR}/duplicate NO_STATIC)

# These two are not made with SKYFIX_PLUGIN: they break the rules on purpose.
foreach(bad bad_abi missing_symbol)
  add_library(skyfix_test_${bad} MODULE ${bad}.cc)
  target_link_libraries(skyfix_test_${bad} PRIVATE skyfix::core)
  set_target_properties(skyfix_test_${bad} PROPERTIES OUTPUT_NAME skyfix_${bad}
    LIBRARY_OUTPUT_DIRECTORY ${SKYFIX_TEST_PLUGIN_DIR}/${bad})
endforeach()
