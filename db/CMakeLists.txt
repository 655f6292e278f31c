# The SQLite scene store: schema, migrations, queries. The only code that speaks SQL.
add_library(tandem_db
  execution_store.cc
  migrations.cc
  scene_store.cc)
tandem_own_headers(tandem_db)
target_link_libraries(tandem_db PUBLIC tandem_model SQLiteCpp absl::status absl::statusor absl::strings)
tandem_warnings(tandem_db)
