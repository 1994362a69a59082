#pragma once
// Thin RAII wrapper over the SQLite C API: a connection, prepared statements,
// transactions. Errors throw ltd::store::SqliteError with SQLite's message.
#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ltd::store {

class SqliteError : public std::runtime_error {
 public:
  SqliteError(const std::string& what, int code) : std::runtime_error(what), code(code) {}
  int code;
};

class Statement;

class Connection {
 public:
  // Opens (creating when allowed) the database file; WAL, foreign keys on,
  // busy timeout set. ":memory:" works for tests.
  explicit Connection(const std::string& path, bool read_only = false);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void exec(std::string_view sql);  // one or more statements, no results
  Statement prepare(std::string_view sql);
  std::int64_t last_insert_rowid() const;
  int changes() const;
  sqlite3* handle() const { return db_; }
  std::string path() const { return path_; }

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(Statement&& o) noexcept;
  Statement& operator=(Statement&& o) noexcept;
  Statement(const Statement&) = delete;

  // Binding: 1-based indices, as SQLite.
  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, double v);
  Statement& bind(int i, std::string_view v);
  Statement& bind(int i, const char* v) { return bind(i, std::string_view(v)); }
  Statement& bind(int i, const std::string& v) { return bind(i, std::string_view(v)); }
  Statement& bind_null(int i);
  // Binds text without copying it: `v` must stay alive and unchanged until the
  // statement is stepped to completion or re-bound (the bulk-insert path).
  Statement& bind_static(int i, std::string_view v);
  Statement& bind_static_opt(int i, const std::optional<std::string>& v) {
    return v ? bind_static(i, std::string_view(*v)) : bind_null(i);
  }
  template <class T>
  Statement& bind(int i, const std::optional<T>& v) {
    return v ? bind(i, *v) : bind_null(i);
  }

  bool step();   // true while a row is available
  void run();    // step to completion, expecting no rows
  void reset();  // reset and clear bindings for reuse

  bool is_null(int col) const;
  std::int64_t int64(int col) const;
  double real(int col) const;
  std::string text(int col) const;
  std::optional<std::int64_t> opt_int64(int col) const;
  std::optional<double> opt_real(int col) const;
  std::optional<std::string> opt_text(int col) const;
  int columns() const;
  std::string column_name(int col) const;
  sqlite3_stmt* handle() const { return st_; }

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* st_ = nullptr;
};

// BEGIN IMMEDIATE on construction, ROLLBACK on destruction unless commit().
class Transaction {
 public:
  explicit Transaction(Connection& c);
  ~Transaction();
  void commit();
  void rollback();  // now, instead of at destruction

 private:
  Connection& c_;
  bool done_ = false;
};

}  // namespace ltd::store
