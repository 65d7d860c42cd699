# coop_mcap: MCAP writer and reader written from the public specification (https://mcap.dev/spec).
# No DDS, no logging library: zlib only, for CRC-32.
find_package(ZLIB REQUIRED)

add_library(coop_mcap STATIC
  src/writer.cpp
  src/reader.cpp
  src/omgidl.cpp
  src/cdr.cpp
  src/csv_export.cpp)
target_include_directories(coop_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_mcap PRIVATE ZLIB::ZLIB)
set_target_properties(coop_mcap PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Unity batches: cdr.cpp's Impl holds types of its anonymous namespace (-Wsubobject-linkage).
set_source_files_properties(src/cdr.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
coop_project_target(coop_mcap)

# coop_mcap_dump FILE: channels, counts per topic, first messages; --json for tools and tests.
add_executable(coop_mcap_dump tools/mcap_dump.cpp)
target_link_libraries(coop_mcap_dump PRIVATE coop_mcap)
coop_project_target(coop_mcap_dump)

# coop_mcap_csv FILE --csv DIR: one CSV per topic, decoded from the omgidl schemas in the file.
add_executable(coop_mcap_csv tools/mcap_csv.cpp)
target_link_libraries(coop_mcap_csv PRIVATE coop_mcap)
coop_project_target(coop_mcap_csv)
