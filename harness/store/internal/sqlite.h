#pragma once

// A thin RAII layer over SQLite's C API, private to harness/store. Every failure throws: a file
// that is not a database, or is corrupt, becomes InputError naming the file; anything else becomes
// InternalError with SQLite's message.

#include <sqlite3.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace horti::store::internal {

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
struct StatementFinalizer {
  void operator()(sqlite3_stmt* statement) const { sqlite3_finalize(statement); }
};

class Database;

// A prepared statement. Bind parameters are 1-based as in SQLite. Result columns are read by
// name: the names are looked up once, when the statement is prepared, and reading a name the
// statement does not return (or returns twice) is a programmer error that names it. A column that
// is an expression needs an alias (`SELECT count(*) AS n`).
class Statement {
 public:
  Statement(Database& db, std::string_view sql);

  Statement& Bind(int index, int64_t value);
  Statement& Bind(int index, int value) { return Bind(index, static_cast<int64_t>(value)); }
  Statement& Bind(int index, double value);
  Statement& Bind(int index, std::string_view text);
  Statement& Bind(int index, const char* text) { return Bind(index, std::string_view(text)); }
  Statement& Bind(int index, const std::string& text) {
    return Bind(index, std::string_view(text));
  }
  Statement& BindBlob(int index, const void* data, size_t size);
  Statement& BindNull(int index);

  // Advances to the next row; false when the statement is done.
  bool Step();
  // Runs a statement that returns no rows (or ignores them).
  void Run();
  void Reset();

  // The current row's value in the column named `column` (after Step() returned true).
  int64_t Int(std::string_view column) const;
  double Double(std::string_view column) const;
  std::string Text(std::string_view column) const;  // NULL reads as ""
  std::string Blob(std::string_view column) const;  // NULL reads as ""
  bool IsNull(std::string_view column) const;

 private:
  // The index of the result column named `column`; aborts naming it when there is none or more
  // than one.
  int Index(std::string_view column) const;

  Database& db_;
  std::unique_ptr<sqlite3_stmt, StatementFinalizer> statement_;
  std::map<std::string, int, std::less<>> columns_;  // name -> index; -1: the name is ambiguous
};

class Database {
 public:
  enum class Access { kReadWrite, kReadOnly };
  // Opens (kReadWrite: creating when absent) the file at `path`.
  Database(const std::string& path, Access access);

  const std::string& path() const { return path_; }
  sqlite3* handle() const { return db_.get(); }

  // Runs one or more statements that return no rows.
  void Exec(std::string_view sql);
  int64_t LastInsertRowId() const { return sqlite3_last_insert_rowid(db_.get()); }
  int Changes() const { return sqlite3_changes(db_.get()); }

  // Throws for a failed SQLite call `rc` while doing `what`.
  [[noreturn]] void Fail(int rc, std::string_view what) const;

 private:
  std::string path_;
  std::unique_ptr<sqlite3, DbCloser> db_;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back when destroyed without Commit() (an exception unwinding).
// IMMEDIATE takes the write lock up front, so two writers queue on the busy timeout instead of
// failing with SQLITE_BUSY half-way through a transaction.
class Transaction {
 public:
  explicit Transaction(Database& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void Commit();

 private:
  Database& db_;
  bool done_ = false;
};

}  // namespace horti::store::internal
