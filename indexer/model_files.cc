#include "indexer/model_files.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "absl/strings/ascii.h"
#include "core/model_info.h"
#include "absl/strings/str_cat.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string NormalAbsolute(const fs::path& p) {
  std::error_code ec;
  fs::path a = fs::absolute(p, ec);
  if (ec) a = p;
  return a.lexically_normal().string();
}

// Part id -> the files that give it, in the order found.
using IdFiles = std::map<std::string, std::vector<std::string>>;

void AddFile(const std::string& id, const std::string& path, IdFiles& ids) {
  std::vector<std::string>& files = ids[id];
  if (std::find(files.begin(), files.end(), path) == files.end()) files.push_back(path);
}

std::string PartIdOf(const fs::path& root, const fs::path& file, bool file_is_root,
                     PartIdMode mode) {
  if (mode == PartIdMode::kRelativePathWithExtension)
    return file_is_root ? file.filename().string() : file.lexically_relative(root).generic_string();
  if (file_is_root || mode == PartIdMode::kStem) return file.stem().string();
  const fs::path rel = file.lexically_relative(root);
  return (rel.parent_path() / rel.stem()).generic_string();
}

// Adds `file` found under `root` to `ids`.
void AddJob(const fs::path& root, const fs::path& file, bool file_is_root, PartIdMode mode,
            IdFiles& ids) {
  AddFile(PartIdOf(root, file, file_is_root, mode), NormalAbsolute(file), ids);
}

absl::Status Walk(const fs::path& root, const fs::path& dir, PartIdMode mode, IdFiles& ids,
                  std::vector<std::string>* warnings) {
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) {
    if (warnings) warnings->push_back(absl::StrCat("cannot list ", dir.string(), ": ", ec.message()));
    return absl::OkStatus();
  }
  std::vector<fs::directory_entry> entries;
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) break;
    entries.push_back(*it);
  }
  if (ec && warnings)
    warnings->push_back(absl::StrCat("cannot list all of ", dir.string(), ": ", ec.message()));
  std::sort(entries.begin(), entries.end(),
            [](const auto& a, const auto& b) { return a.path() < b.path(); });
  for (const fs::directory_entry& e : entries) {
    const fs::file_status link_status = e.symlink_status(ec);
    if (fs::is_directory(link_status)) {
      if (absl::Status s = Walk(root, e.path(), mode, ids, warnings); !s.ok()) return s;
      continue;
    }
    if (!IsModelFileName(e.path().filename().string())) continue;
    // A symbolic link to a directory is not followed; any other entry with
    // a model name is a job (the indexer reports what is wrong with it).
    if (fs::is_symlink(link_status) && fs::is_directory(e.status(ec))) continue;
    AddJob(root, e.path(), false, mode, ids);
  }
  return absl::OkStatus();
}

std::vector<ModelJob> ToJobs(const IdFiles& ids) {
  std::vector<ModelJob> jobs;
  jobs.reserve(ids.size());
  for (const auto& [id, files] : ids) {
    ModelJob job{id, files.front(), {}};
    job.also_given_by.assign(files.begin() + 1, files.end());
    jobs.push_back(std::move(job));
  }
  return jobs;
}

struct CsvRow {
  int line = 0;  // 1-based line where the row starts
  std::vector<std::string> fields;
};

// RFC 4180 with lenient whitespace: unquoted fields are trimmed.
absl::StatusOr<std::vector<CsvRow>> ParseCsv(std::string_view text, const std::string& name) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 BOM (spreadsheets)
  std::vector<CsvRow> rows;
  CsvRow row;
  std::string field;
  bool quoted_field = false;  // the current field was quoted
  bool row_has_content = false;
  int line = 1;
  row.line = 1;
  auto end_field = [&] {
    row.fields.push_back(quoted_field ? field : std::string(absl::StripAsciiWhitespace(field)));
    if (quoted_field || !row.fields.back().empty()) row_has_content = true;
    field.clear();
    quoted_field = false;
  };
  auto end_row = [&] {
    end_field();
    if (row_has_content) rows.push_back(std::move(row));
    row = CsvRow();
    row.line = line;
    row_has_content = false;
  };
  size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '"' && absl::StripAsciiWhitespace(field).empty() && !quoted_field) {
      // A quoted field: up to the closing quote, "" is a quote.
      const int start_line = line;
      field.clear();
      quoted_field = true;
      ++i;
      bool closed = false;
      while (i < text.size()) {
        if (text[i] == '"') {
          if (i + 1 < text.size() && text[i + 1] == '"') {
            field.push_back('"');
            i += 2;
            continue;
          }
          ++i;
          closed = true;
          break;
        }
        if (text[i] == '\n') ++line;
        field.push_back(text[i++]);
      }
      if (!closed)
        return absl::InvalidArgumentError(
            absl::StrCat(name, ":", start_line, ": unterminated quoted field"));
      // Only whitespace may follow the closing quote before the separator.
      while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
      if (i < text.size() && text[i] != ',' && text[i] != '\n' && text[i] != '\r')
        return absl::InvalidArgumentError(
            absl::StrCat(name, ":", line, ": text after a closing quote"));
      continue;
    }
    if (c == ',') {
      end_field();
    } else if (c == '\n') {
      ++line;
      end_row();
    } else if (c == '\r') {
      // Part of CRLF (or a lone CR): ends nothing by itself.
    } else if (quoted_field) {
      return absl::InvalidArgumentError(absl::StrCat(name, ":", line, ": text after a closing quote"));
    } else {
      field.push_back(c);
    }
    ++i;
  }
  end_row();
  return rows;
}

}  // namespace

bool IsModelFileName(std::string_view name) {
  return FormatFromExtension(name).has_value();
}

absl::StatusOr<std::vector<ModelJob>> FindModelFiles(const std::vector<std::string>& roots,
                                                     PartIdMode mode,
                                                     std::vector<std::string>* warnings) {
  IdFiles ids;
  for (const std::string& root_text : roots) {
    const fs::path root(root_text);
    std::error_code ec;
    const fs::file_status st = fs::status(root, ec);
    if (!fs::exists(st)) return absl::NotFoundError(absl::StrCat(root_text, ": no such file or directory"));
    if (fs::is_directory(st)) {
      if (absl::Status s = Walk(root, root, mode, ids, warnings); !s.ok()) return s;
      continue;
    }
    if (!IsModelFileName(root.filename().string()))
      return absl::InvalidArgumentError(absl::StrCat(
          root_text, ": not a model file (.step/.stp, .iges/.igs, .brep/.brp) or a directory"));
    AddJob(root.parent_path(), root, true, mode, ids);
  }
  return ToJobs(ids);
}

absl::StatusOr<std::vector<ModelJob>> ParseManifest(std::string_view text,
                                                    const std::string& folder,
                                                    const std::string& name) {
  absl::StatusOr<std::vector<CsvRow>> rows = ParseCsv(text, name);
  if (!rows.ok()) return rows.status();
  size_t id_column = 0, path_column = 1, first = 0;
  if (!rows->empty()) {
    const std::vector<std::string>& head = rows->front().fields;
    auto find = [&](const char* column) {
      for (size_t i = 0; i < head.size(); ++i)
        if (Lower(head[i]) == column) return static_cast<int>(i);
      return -1;
    };
    const int id = find("part_id"), path = find("file_path");
    if (id >= 0 && path >= 0) {
      id_column = id;
      path_column = path;
      first = 1;
    }
  }
  const size_t needed = std::max(id_column, path_column) + 1;
  IdFiles ids;
  for (size_t r = first; r < rows->size(); ++r) {
    const CsvRow& row = (*rows)[r];
    if (row.fields.size() < needed)
      return absl::InvalidArgumentError(absl::StrCat(name, ":", row.line, ": expected ", needed,
                                                     " columns (part_id, file_path), found ",
                                                     row.fields.size()));
    const std::string& id = row.fields[id_column];
    const std::string& file = row.fields[path_column];
    if (id.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ":", row.line, ": empty part_id"));
    if (file.empty())
      return absl::InvalidArgumentError(absl::StrCat(name, ":", row.line, ": empty file_path"));
    fs::path p(file);
    if (p.is_relative()) p = fs::path(folder) / p;
    AddFile(id, NormalAbsolute(p), ids);
  }
  return ToJobs(ids);
}

absl::StatusOr<std::vector<ModelJob>> ReadManifest(const std::string& csv_path) {
  std::error_code ec;
  if (!fs::exists(csv_path, ec)) return absl::NotFoundError(absl::StrCat(csv_path, ": no such file"));
  std::ifstream in(csv_path, std::ios::binary);
  if (!in) return absl::PermissionDeniedError(absl::StrCat(csv_path, ": cannot be opened"));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return absl::UnavailableError(absl::StrCat(csv_path, ": read error"));
  const fs::path folder = fs::absolute(fs::path(csv_path), ec).parent_path();
  return ParseManifest(text.str(), folder.string(), csv_path);
}

}  // namespace isodex
