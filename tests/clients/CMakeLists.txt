# Cross-language clients (Python grpcio, Node grpc-js) against the real server, and buf lint of the API.
add_test(NAME client_checks
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_client_checks.sh $<TARGET_FILE:tandem-server> $<TARGET_FILE:tandem>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(client_checks PROPERTIES TIMEOUT 180 LABELS grpc_transport)
add_test(NAME buf_lint COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/node/node_modules/.bin/buf lint
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/proto)
add_test(NAME buf_breaking COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/buf_breaking.sh
         ${CMAKE_CURRENT_SOURCE_DIR}/node/node_modules/.bin/buf ${PROJECT_SOURCE_DIR})
set_tests_properties(buf_breaking PROPERTIES SKIP_RETURN_CODE 77)
