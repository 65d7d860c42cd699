# Protobuf schemas (scenario files, run summaries): always built, no DDS needed.
file(GLOB COOP_PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/proto)
add_library(coop_proto ${COOP_CORE_LIBRARY_TYPE})
protobuf_generate(TARGET coop_proto LANGUAGE cpp PROTOS ${COOP_PROTO_FILES}
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/proto)
target_include_directories(coop_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/proto)
target_link_libraries(coop_proto PUBLIC protobuf::libprotobuf)
# protoc's files each define the same file-local tables: never batched.
set_target_properties(coop_proto PROPERTIES POSITION_INDEPENDENT_CODE ON UNITY_BUILD OFF)

# DDS types: every idl/*.idl compiled by fastddsgen into one library.
if(COOP_WITH_DDS)
  file(GLOB COOP_IDL_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.idl)
  coop_add_idl_library(coop_idl IDL_FILES ${COOP_IDL_FILES})
endif()
