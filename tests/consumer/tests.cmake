# find_package(afm) from an installed tree, in a separate consumer project.
add_test(NAME test_consumer_find_package
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
          -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/consumer/project
          -DWORK=${PROJECT_BINARY_DIR}/consumer-test
          -DSANITIZE=${AFM_SANITIZE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
