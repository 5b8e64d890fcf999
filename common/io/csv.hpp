#pragma once
// Result tables as CSV (RFC 4180), written atomically so that a reader never sees half a table.
//
// Writing: numbers use the shortest text that reads back to the same double (fmt "{}"), NaN is
// written "nan"; strings are quoted only when they hold a comma, a quote or a line break; lines end
// in "\n". Reading (parse_csv) returns every cell as text; CsvCell::number() converts it back.
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace bagnold {

// One table cell: a double, an integer or a string.
class CsvCell {
public:
  using Value = std::variant<double, std::int64_t, std::uint64_t, std::string>;

  CsvCell(double x) : value_(x) {} // NOLINT(google-explicit-constructor): cells are built from braced lists
  template <std::signed_integral I>
  CsvCell(I x) : value_(static_cast<std::int64_t>(x)) {} // NOLINT
  template <std::unsigned_integral I>
  requires(!std::same_as<I, bool>) CsvCell(I x) : value_(static_cast<std::uint64_t>(x)) {} // NOLINT
  CsvCell(std::string s) : value_(std::move(s)) {}                                         // NOLINT
  CsvCell(std::string_view s) : value_(std::string(s)) {}                                  // NOLINT
  CsvCell(const char* s) : value_(std::string(s)) {}                                       // NOLINT
  // A bool would otherwise silently become 0/1 (and a stray pointer a bool): say what you mean.
  CsvCell(bool) = delete;

  [[nodiscard]] const Value& value() const { return value_; }
  [[nodiscard]] bool is_string() const { return std::holds_alternative<std::string>(value_); }
  // The cell as written to the file, before any quoting.
  [[nodiscard]] std::string text() const;
  // The cell as a double; a string cell (every cell of a parsed table) is parsed, including "nan"
  // and "inf". InputError if the text is not a number.
  [[nodiscard]] double number() const;

  friend bool operator==(const CsvCell&, const CsvCell&) = default;

private:
  Value value_;
};

using CsvRow = std::vector<CsvCell>;

class CsvTable {
public:
  // Column names must be non-empty, unique snake_case ([a-z][a-z0-9_]*); std::logic_error otherwise
  // (a bad name is a programming error, and column names are what users grep for).
  explicit CsvTable(std::vector<std::string> header);

  [[nodiscard]] const std::vector<std::string>& header() const { return header_; }
  [[nodiscard]] const std::vector<CsvRow>& rows() const { return rows_; }
  [[nodiscard]] std::size_t row_count() const { return rows_.size(); }
  [[nodiscard]] std::size_t column_count() const { return header_.size(); }

  // std::logic_error if the row length differs from the header.
  void add_row(CsvRow row);

  [[nodiscard]] std::optional<std::size_t> find_column(std::string_view name) const;
  // Index of a column; InputError naming the column if the table has none of that name.
  [[nodiscard]] std::size_t column(std::string_view name) const;
  [[nodiscard]] const CsvCell& at(std::size_t row, std::string_view column_name) const;

  [[nodiscard]] std::string str() const;
  // Writes str() atomically (see write_file_atomically).
  void write(const std::filesystem::path& path) const;

private:
  struct Unchecked {};
  CsvTable(std::vector<std::string> header, Unchecked) : header_(std::move(header)) {}
  friend CsvTable parse_csv(std::string_view text, std::string_view source);

  std::vector<std::string> header_;
  std::vector<CsvRow> rows_;
};

// Reads RFC 4180 text: first record = header, every cell returned as a string. Accepts "\n",
// "\r\n" or "\r" line ends, quoted fields with embedded commas, quotes ("") and line breaks, and a
// leading UTF-8 byte-order mark. The header is taken as written (not checked for snake_case), so
// that foreign files can be read. InputError naming `source` and the line on malformed input
// (empty text, unterminated quote, text after a closing quote, a quote inside an unquoted field,
// a record whose field count differs from the header's).
[[nodiscard]] CsvTable parse_csv(std::string_view text, std::string_view source = "CSV text");
// parse_csv of a file's content, with the path as the source.
[[nodiscard]] CsvTable read_csv(const std::filesystem::path& path);

// A time series that grows during a run. Rows are kept (formatted) in memory and flush() rewrites
// the whole file atomically, so a crash leaves the last flushed state, never a truncated line.
// Rewriting costs O(file size) per flush: flush at a sensible interval, not after every row.
class TimeSeriesWriter {
public:
  // std::logic_error on a bad header (as CsvTable). Nothing is written until the first flush().
  TimeSeriesWriter(std::filesystem::path path, const std::vector<std::string>& header);
  TimeSeriesWriter(const TimeSeriesWriter&) = delete;
  TimeSeriesWriter& operator=(const TimeSeriesWriter&) = delete;
  TimeSeriesWriter(TimeSeriesWriter&& other) noexcept;
  TimeSeriesWriter& operator=(TimeSeriesWriter&&) = delete;
  // Best-effort flush of rows appended since the last flush() (so an exception unwinding a run
  // still keeps them).
  // Errors are swallowed here; call flush() to see them.
  ~TimeSeriesWriter();

  // std::logic_error if the row length differs from the header.
  void append(const CsvRow& row);
  // Rewrites the file with the header and every row so far; InputError if it cannot be written.
  void flush();

  [[nodiscard]] std::size_t row_count() const { return rows_; }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

private:
  std::filesystem::path path_;
  std::size_t columns_;
  std::string text_; // header line + formatted rows: flush() only writes, never reformats
  std::size_t rows_ = 0;
  bool dirty_ = false; // rows appended since the last flush()
};

} // namespace bagnold
