# The SQLite scene store: schema, migrations, queries. The only code that speaks SQL.
add_library(tandem_db
  execution_store.cc
  migrations.cc
  scene_store.cc)
target_include_directories(tandem_db PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tandem_db PUBLIC tandem_model SQLiteCpp absl::status absl::statusor absl::strings)
tandem_warnings(tandem_db)
