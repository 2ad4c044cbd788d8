#include "harness/store/internal/sqlite.h"

#include "core/error.h"

namespace horti::store::internal {

Database::Database(const std::string& path, Access access) : path_(path) {
  sqlite3* raw = nullptr;
  const int flags = access == Access::kReadOnly ? SQLITE_OPEN_READONLY
                                                : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  db_.reset(raw);
  if (rc != SQLITE_OK) {
    if (rc == SQLITE_CANTOPEN) {
      throw InputError(path, "",
                       access == Access::kReadOnly
                           ? "cannot open the results database (does the file exist?)"
                           : "cannot open or create the results database");
    }
    Fail(rc, "opening");
  }
  sqlite3_extended_result_codes(raw, 1);
}

void Database::Fail(int rc, std::string_view what) const {
  const int primary = rc & 0xff;
  const std::string message = db_ ? sqlite3_errmsg(db_.get()) : sqlite3_errstr(rc);
  if (primary == SQLITE_NOTADB || primary == SQLITE_CORRUPT) {
    throw InputError(path_, "",
                     std::string(primary == SQLITE_NOTADB ? "not a SQLite database"
                                                          : "the database file is corrupt") +
                         " (" + message + ")");
  }
  if (primary == SQLITE_READONLY) {
    throw InputError(path_, "", "the results database is read-only (" + message + ")");
  }
  throw InternalError(path_ + ": SQLite error while " + std::string(what) + ": " + message);
}

void Database::Exec(std::string_view sql) {
  const std::string text(sql);
  const int rc = sqlite3_exec(db_.get(), text.c_str(), nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) Fail(rc, "running '" + text.substr(0, 60) + "'");
}

Statement::Statement(Database& db, std::string_view sql) : db_(db) {
  sqlite3_stmt* raw = nullptr;
  const int rc =
      sqlite3_prepare_v2(db.handle(), sql.data(), static_cast<int>(sql.size()), &raw, nullptr);
  statement_.reset(raw);
  if (rc != SQLITE_OK) db.Fail(rc, "preparing '" + std::string(sql.substr(0, 60)) + "'");
  const int count = sqlite3_column_count(raw);
  for (int i = 0; i < count; ++i) {
    const auto [it, inserted] = columns_.emplace(sqlite3_column_name(raw, i), i);
    if (!inserted) it->second = -1;
  }
}

int Statement::Index(std::string_view column) const {
  const auto it = columns_.find(column);
  if (it != columns_.end() && it->second >= 0) return it->second;
  const std::string sql = std::string(sqlite3_sql(statement_.get())).substr(0, 80);
  HORTI_UNREACHABLE("result column '" + std::string(column) + "' is " +
                    (it == columns_.end() ? "not returned" : "returned twice") + " by '" + sql +
                    "'");
}

Statement& Statement::Bind(int index, int64_t value) {
  const int rc = sqlite3_bind_int64(statement_.get(), index, value);
  if (rc != SQLITE_OK) db_.Fail(rc, "binding a parameter");
  return *this;
}

Statement& Statement::Bind(int index, double value) {
  const int rc = sqlite3_bind_double(statement_.get(), index, value);
  if (rc != SQLITE_OK) db_.Fail(rc, "binding a parameter");
  return *this;
}

Statement& Statement::Bind(int index, std::string_view text) {
  const int rc = sqlite3_bind_text64(statement_.get(), index, text.data(), text.size(),
                                     SQLITE_TRANSIENT, SQLITE_UTF8);
  if (rc != SQLITE_OK) db_.Fail(rc, "binding a parameter");
  return *this;
}

Statement& Statement::BindBlob(int index, const void* data, size_t size) {
  // A null pointer would bind NULL instead of an empty blob.
  static const char kEmpty = 0;
  const int rc = sqlite3_bind_blob64(statement_.get(), index, size == 0 ? &kEmpty : data, size,
                                     SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) db_.Fail(rc, "binding a parameter");
  return *this;
}

Statement& Statement::BindNull(int index) {
  const int rc = sqlite3_bind_null(statement_.get(), index);
  if (rc != SQLITE_OK) db_.Fail(rc, "binding a parameter");
  return *this;
}

bool Statement::Step() {
  const int rc = sqlite3_step(statement_.get());
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  db_.Fail(rc, "running a statement");
}

void Statement::Run() {
  while (Step()) {
  }
}

void Statement::Reset() {
  sqlite3_reset(statement_.get());
  sqlite3_clear_bindings(statement_.get());
}

int64_t Statement::Int(std::string_view column) const {
  return sqlite3_column_int64(statement_.get(), Index(column));
}

double Statement::Double(std::string_view column) const {
  return sqlite3_column_double(statement_.get(), Index(column));
}

std::string Statement::Text(std::string_view column) const {
  const int i = Index(column);
  const unsigned char* text = sqlite3_column_text(statement_.get(), i);
  if (text == nullptr) return {};
  return std::string(reinterpret_cast<const char*>(text),
                     static_cast<size_t>(sqlite3_column_bytes(statement_.get(), i)));
}

std::string Statement::Blob(std::string_view column) const {
  const int i = Index(column);
  const void* data = sqlite3_column_blob(statement_.get(), i);
  if (data == nullptr) return {};
  return std::string(static_cast<const char*>(data),
                     static_cast<size_t>(sqlite3_column_bytes(statement_.get(), i)));
}

bool Statement::IsNull(std::string_view column) const {
  return sqlite3_column_type(statement_.get(), Index(column)) == SQLITE_NULL;
}

Transaction::Transaction(Database& db) : db_(db) { db_.Exec("BEGIN IMMEDIATE"); }

Transaction::~Transaction() {
  if (!done_) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::Commit() {
  db_.Exec("COMMIT");
  done_ = true;
}

}  // namespace horti::store::internal
