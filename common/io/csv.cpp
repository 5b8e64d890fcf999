#include "common/io/csv.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h> // fmt::join

#include "common/errors.hpp"
#include "common/io/atomic_file.hpp"

namespace bagnold {

namespace {

bool is_snake_case(std::string_view name) {
  if (name.empty() || !(name[0] >= 'a' && name[0] <= 'z')) return false;
  for (char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

void check_header(const std::vector<std::string>& header) {
  if (header.empty()) throw std::logic_error("CSV header has no columns");
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (!is_snake_case(header[i]))
      throw std::logic_error(fmt::format("CSV column name '{}' is not snake_case ([a-z][a-z0-9_]*)", header[i]));
    for (std::size_t j = 0; j < i; ++j)
      if (header[j] == header[i]) throw std::logic_error(fmt::format("CSV column '{}' appears twice", header[i]));
  }
}

void check_row_length(std::size_t got, std::size_t expected) {
  if (got != expected)
    throw std::logic_error(fmt::format("CSV row has {} cells, the header has {} columns", got, expected));
}

std::string format_number(double x) {
  // fmt writes a negative NaN as "-nan"; the sign of a NaN carries no meaning in a result table.
  if (std::isnan(x)) return "nan";
  return fmt::format("{}", x);
}

bool needs_quotes(std::string_view s) { return s.find_first_of(",\"\n\r") != std::string_view::npos; }

void append_field(std::string& out, std::string_view s) {
  if (!needs_quotes(s)) {
    out += s;
    return;
  }
  out += '"';
  for (char c : s) {
    if (c == '"') out += '"'; // RFC 4180: a quote inside a quoted field is doubled
    out += c;
  }
  out += '"';
}

void append_line(std::string& out, const std::vector<std::string>& fields) {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) out += ',';
    append_field(out, fields[i]);
  }
  out += '\n';
}

void append_row(std::string& out, const CsvRow& row) {
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (i) out += ',';
    append_field(out, row[i].text());
  }
  out += '\n';
}

// A one-pass RFC 4180 reader. `line` counts physical lines for error messages.
class CsvParser {
public:
  CsvParser(std::string_view text, std::string_view source) : text_(text), source_(source) {
    if (text_.starts_with("\xEF\xBB\xBF")) text_.remove_prefix(3);
  }

  [[nodiscard]] bool at_end() const { return pos_ >= text_.size(); }
  [[nodiscard]] std::size_t line() const { return line_; }

  // Precondition: !at_end().
  std::vector<std::string> record() {
    std::vector<std::string> fields;
    for (;;) {
      fields.push_back(field());
      if (at_end()) return fields;
      if (text_[pos_] == ',') {
        ++pos_;
        continue;
      }
      end_of_line();
      return fields;
    }
  }

  [[noreturn]] void fail(std::size_t line, std::string_view reason) const {
    throw InputError(fmt::format("{}: line {}: {}", source_, line, reason));
  }

private:
  [[nodiscard]] bool at_separator() const {
    const char c = text_[pos_];
    return c == ',' || c == '\n' || c == '\r';
  }

  std::string field() {
    if (!at_end() && text_[pos_] == '"') return quoted_field();
    const std::size_t start = pos_;
    while (!at_end() && !at_separator()) {
      if (text_[pos_] == '"') fail(line_, "a quote inside an unquoted field (quote the whole field)");
      ++pos_;
    }
    return std::string(text_.substr(start, pos_ - start));
  }

  std::string quoted_field() {
    const std::size_t opened_on = line_;
    ++pos_; // opening quote
    std::string out;
    for (;;) {
      if (at_end()) fail(opened_on, "unterminated quoted field");
      const char c = text_[pos_++];
      if (c == '"') {
        if (!at_end() && text_[pos_] == '"') {
          out += '"';
          ++pos_;
          continue;
        }
        if (!at_end() && !at_separator()) fail(line_, "text after a closing quote");
        return out;
      }
      if (c == '\n') ++line_;
      out += c;
    }
  }

  void end_of_line() {
    if (text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n') ++pos_;
    ++pos_;
    ++line_;
  }

  std::string_view text_;
  std::string_view source_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

double parse_number(std::string_view s) {
  double x = 0.0;
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (first != last && *first == '+') ++first; // from_chars rejects a leading '+', other tools write it
  const auto [end, ec] = std::from_chars(first, last, x);
  if (ec != std::errc() || end != last || first == last)
    throw InputError(fmt::format("CSV cell '{}' is not a number", s));
  return x;
}

} // namespace

std::string CsvCell::text() const {
  struct Visitor {
    std::string operator()(double x) const { return format_number(x); }
    std::string operator()(std::int64_t i) const { return fmt::format("{}", i); }
    std::string operator()(std::uint64_t i) const { return fmt::format("{}", i); }
    std::string operator()(const std::string& s) const { return s; }
  };
  return std::visit(Visitor{}, value_);
}

double CsvCell::number() const {
  struct Visitor {
    double operator()(double x) const { return x; }
    double operator()(std::int64_t i) const { return static_cast<double>(i); }
    double operator()(std::uint64_t i) const { return static_cast<double>(i); }
    double operator()(const std::string& s) const { return parse_number(s); }
  };
  return std::visit(Visitor{}, value_);
}

CsvTable::CsvTable(std::vector<std::string> header) : header_(std::move(header)) { check_header(header_); }

void CsvTable::add_row(CsvRow row) {
  check_row_length(row.size(), header_.size());
  rows_.push_back(std::move(row));
}

std::optional<std::size_t> CsvTable::find_column(std::string_view name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return i;
  return std::nullopt;
}

std::size_t CsvTable::column(std::string_view name) const {
  if (auto i = find_column(name)) return *i;
  throw InputError(fmt::format("CSV table has no column '{}' (columns: {})", name, fmt::join(header_, ", ")));
}

const CsvCell& CsvTable::at(std::size_t row, std::string_view column_name) const {
  return rows_.at(row).at(column(column_name));
}

std::string CsvTable::str() const {
  std::string out;
  append_line(out, header_);
  for (const auto& row : rows_) append_row(out, row);
  return out;
}

void CsvTable::write(const std::filesystem::path& path) const { write_file_atomically(path, str()); }

CsvTable parse_csv(std::string_view text, std::string_view source) {
  CsvParser parser(text, source);
  if (parser.at_end()) parser.fail(1, "empty (no header line)");
  CsvTable table(parser.record(), CsvTable::Unchecked{});
  while (!parser.at_end()) {
    const std::size_t line = parser.line();
    std::vector<std::string> fields = parser.record();
    if (fields.size() != table.column_count())
      parser.fail(line, fmt::format("{} fields, the header has {}", fields.size(), table.column_count()));
    CsvRow row(fields.begin(), fields.end());
    table.rows_.push_back(std::move(row));
  }
  return table;
}

CsvTable read_csv(const std::filesystem::path& path) { return parse_csv(read_file(path), path.string()); }

TimeSeriesWriter::TimeSeriesWriter(std::filesystem::path path, const std::vector<std::string>& header)
    : path_(std::move(path)), columns_(header.size()) {
  check_header(header);
  append_line(text_, header);
}

TimeSeriesWriter::TimeSeriesWriter(TimeSeriesWriter&& other) noexcept
    : path_(std::move(other.path_)), columns_(other.columns_), text_(std::move(other.text_)), rows_(other.rows_),
      dirty_(other.dirty_) {
  other.dirty_ = false; // only one object may write the file
}

TimeSeriesWriter::~TimeSeriesWriter() {
  if (!dirty_) return;
  try {
    flush();
  } catch (...) {
    // A destructor must not throw; the caller that cares about errors calls flush() itself.
  }
}

void TimeSeriesWriter::append(const CsvRow& row) {
  check_row_length(row.size(), columns_);
  append_row(text_, row);
  ++rows_;
  dirty_ = true;
}

void TimeSeriesWriter::flush() {
  write_file_atomically(path_, text_);
  dirty_ = false;
}

} // namespace bagnold
