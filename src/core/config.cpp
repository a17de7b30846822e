#include "core/config.h"

#include "core/error.h"

#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace ss {

namespace {

std::string fmt_num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string node_text(const toml::node& n) {
  std::ostringstream s;
  if (n.is_string()) {
    s << '"' << n.as_string()->get() << '"';
  } else if (n.is_table()) {
    s << "(a table)";
  } else if (n.is_array()) {
    s << *n.as_array();
  } else if (auto d = n.value<double>()) {
    s << fmt_num(*d);
  } else if (n.is_boolean()) {
    s << (n.as_boolean()->get() ? "true" : "false");
  } else {
    s << "(" << n.type() << ")";
  }
  return s.str();
}

// Splits "a.b[2].c" into the parent path "a.b[2]" and the last key "c".
std::pair<std::string, std::string> split_last(const std::string& key) {
  auto p = key.rfind('.');
  if (p == std::string::npos) return {"", key};
  return {key.substr(0, p), key.substr(p + 1)};
}

// Table at `path` inside `root`, created (plain keys only) when missing.
toml::table* ensure_table(toml::table& root, const std::string& path) {
  if (path.empty()) return &root;
  if (auto* t = root.at_path(path).as_table()) return t;
  auto [parent, last] = split_last(path);
  if (last.find('[') != std::string::npos) return nullptr;  // array elements are never created
  toml::table* pt = ensure_table(root, parent);
  if (!pt) return nullptr;
  auto [it, ok] = pt->insert_or_assign(last, toml::table{});
  (void)ok;
  return it->second.as_table();
}

/// Most parts a key may have (a.b.c has 3): deeper keys are refused before parsing, since the
/// parser and the tables recurse once per part.
constexpr int kMaxKeyParts = 32;

/// Refuses, before the TOML parser sees it, a key with more than kMaxKeyParts dotted parts (in
/// a table header, before '=', or inside an inline table). Strings and comments are skipped.
void check_key_depth(const std::string& text, const std::string& source) {
  int line = 1, parts = 1;
  bool key_ctx = true;           // reading a key (line start, after '{' or ',' in an inline table)
  std::vector<char> nest;        // open '[' (value arrays and headers) and '{'
  bool header = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    auto fail = [&] {
      throw ConfigError(source, "", "",
                        "line " + std::to_string(line) + ": a key with more than " +
                            std::to_string(kMaxKeyParts) + " dotted parts (nesting that deep is "
                            "not a case file)");
    };
    if (c == '\n') {
      ++line;
      if (nest.empty() || header) {
        key_ctx = true;
        header = false;
        nest.clear();
      }
      parts = 1;
      continue;
    }
    if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '"' || c == '\'') {
      const bool triple = text.compare(i, 3, std::string(3, c)) == 0;
      const std::string close = triple ? std::string(3, c) : std::string(1, c);
      std::size_t j = i + close.size();
      for (; j < text.size(); ++j) {
        if (c == '"' && text[j] == '\\') {
          ++j;
          continue;
        }
        if (text[j] == '\n') ++line;
        if (text.compare(j, close.size(), close) == 0) break;
      }
      i = std::min(text.size(), j + close.size()) - 1;
      continue;
    }
    if (key_ctx) {
      if (c == '.' && ++parts > kMaxKeyParts) fail();
      if (c == '[' && nest.empty()) header = true;
      if (c == '=') {
        key_ctx = false;
        parts = 1;
      }
      if (c == ']' && header) {
        key_ctx = false;
        parts = 1;
      }
      continue;
    }
    if (c == '[' || c == '{') nest.push_back(c);
    if ((c == ']' || c == '}') && !nest.empty()) nest.pop_back();
    if (c == '{' || (c == ',' && !nest.empty() && nest.back() == '{')) {
      key_ctx = true;
      parts = 1;
    }
  }
}

/// Checks a --set key: dotted parts of letters, digits, '_' and '-', each optionally indexed
/// ([N]), at most kMaxKeyParts of them.
void check_override_key(const std::string& assignment, const std::string& key) {
  auto bad = [&](const std::string& why) {
    throw ConfigError("--set " + assignment, key, "", why + "; a key is dotted parts of letters, "
                      "digits, '_' and '-', each with an optional [index] for arrays of tables, "
                      "e.g. scene.walls[0].radius");
  };
  int parts = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (++parts > kMaxKeyParts) bad("more than " + std::to_string(kMaxKeyParts) + " parts");
    std::size_t k = 0;
    while (k < part.size() && (std::isalnum(static_cast<unsigned char>(part[k])) || part[k] == '_' ||
                               part[k] == '-'))
      ++k;
    if (k == 0) bad("an empty part");
    while (k < part.size()) {  // [N][M]...
      if (part[k] != '[') bad("'" + part + "' is not a key part");
      std::size_t e = part.find(']', k);
      if (e == std::string::npos || e == k + 1) bad("'" + part + "' has a malformed [index]");
      for (std::size_t q = k + 1; q < e; ++q)
        if (!std::isdigit(static_cast<unsigned char>(part[q]))) bad("'" + part + "' has a malformed [index]");
      k = e + 1;
    }
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
}

}  // namespace

bool Bounds::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Bounds::describe() const {
  const bool has_lo = lo > -1e307, has_hi = hi < 1e307;
  if (!has_lo && !has_hi) return "must be a finite number";
  std::string s = "must be ";
  if (has_lo && has_hi) {
    s += std::string("in ") + (lo_open ? "(" : "[") + fmt_num(lo) + ", " + fmt_num(hi) +
         (hi_open ? ")" : "]");
  } else if (has_lo) {
    s += (lo_open ? "> " : ">= ") + fmt_num(lo);
  } else {
    s += (hi_open ? "< " : "<= ") + fmt_num(hi);
  }
  return s;
}

struct Config::Impl {
  /// The list at `key` (marked known), nullptr when absent; anything else than a list fails
  /// with "expected <what>".
  const toml::array* list_at(Config& c, const std::string& key, const std::string& what) {
    known.insert(key);
    auto node = root.at_path(key);
    if (!node) return nullptr;
    const toml::array* a = node.as_array();
    if (!a) c.fail(key, node_text(*node.node()), "expected " + what);
    return a;
  }
  std::string source;
  toml::table root;
  toml::table resolved;
  std::set<std::string> known;
  std::map<std::string, std::string> override_text;  // key -> the --set assignment

  std::string where(const std::string& key) const {
    auto it = override_text.find(key);
    if (it != override_text.end()) return "--set " + it->second;
    return source;
  }

  void record(const std::string& key, toml::node&& value) {
    auto [parent, last] = split_last(key);
    if (toml::table* t = ensure_table(resolved, parent)) t->insert_or_assign(last, std::move(value));
  }
};

Config::Config() : impl_(std::make_unique<Impl>()) {}
Config::~Config() = default;
Config::Config(Config&&) noexcept = default;
Config& Config::operator=(Config&&) noexcept = default;
Config::Config(const Config& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
Config& Config::operator=(const Config& o) {
  if (this != &o) impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}

Config Config::from_string(const std::string& text, const std::string& source) {
  Config c;
  c.impl_->source = source;
  check_key_depth(text, source);
  try {
    c.impl_->root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream pos;
    pos << "line " << e.source().begin.line << ", column " << e.source().begin.column;
    throw ConfigError(source, "", "", "TOML syntax error at " + pos.str() + ": " +
                                          std::string(e.description()));
  }
  c.impl_->resolved = c.impl_->root;
  return c;
}

Config Config::from_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path, "", "", "is a directory, not a case file (give a .toml file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, "", "", "cannot open the case file (missing or unreadable)");
  std::stringstream ss;
  ss << in.rdbuf();
  return from_string(ss.str(), path);
}

void Config::set_override(const std::string& assignment) {
  auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set " + assignment, "", "",
                      "expected key=value, e.g. --set contact.normal=hertz");
  std::string key = assignment.substr(0, eq);
  std::string value = assignment.substr(eq + 1);
  check_override_key(assignment, key);
  toml::table parsed;
  bool ok = true;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    ok = false;
  }
  auto [parent, last] = split_last(key);
  toml::table* t = ensure_table(impl_->root, parent);
  if (!t)
    throw ConfigError("--set " + assignment, key, "",
                      "its parent '" + parent + "' is not a table of the case (an array element "
                      "that does not exist?)");
  // A bare word is a string; a value that starts like a TOML string, array or table must parse.
  if (!(ok && parsed.contains("v")) && !value.empty() &&
      (value.front() == '"' || value.front() == '\'' || value.front() == '[' || value.front() == '{'))
    throw ConfigError("--set " + assignment, key, value,
                      "is not a TOML value (a string in quotes, a number, true/false, [list] or "
                      "{table}; a bare word is taken as a string)");
  if (ok && parsed.contains("v")) {
    t->insert_or_assign(last, *parsed.get("v"));
  } else {
    t->insert_or_assign(last, value);  // a bare word is a string
  }
  impl_->override_text[key] = assignment;
  if (toml::table* r = ensure_table(impl_->resolved, parent)) {
    if (ok && parsed.contains("v")) r->insert_or_assign(last, *parsed.get("v"));
    else r->insert_or_assign(last, value);
  }
}

const std::string& Config::source() const { return impl_->source; }

bool Config::has(const std::string& key) const {
  return static_cast<bool>(impl_->root.at_path(key));
}

std::string fmt_number(double v) { return fmt_num(v); }

std::string Config::where(const std::string& key) const { return impl_->where(key); }

void Config::fail(const std::string& key, const std::string& value,
                  const std::string& allowed) const {
  throw ConfigError(impl_->where(key), key, value, allowed);
}

double Config::number(const std::string& key, Bounds b, const std::string& unit) {
  impl_->known.insert(key);
  auto node = impl_->root.at_path(key);
  if (!node) fail(key, "", "is required (" + b.describe() + (unit.empty() ? "" : " " + unit) + ")");
  double v = 0;
  std::string provenance;
  if (node.is_string()) {
    const std::string s = node.as_string()->get();
    const std::string prefix = "tc105:";
    if (s.rfind(prefix, 0) != 0)
      fail(key, node_text(*node.node()),
           "expected a number" + (unit.empty() ? "" : " in " + unit) +
               " or a reference \"tc105:<table.key>\" to data/tc105.toml");
    const std::string ref = s.substr(prefix.size());
    auto fact = tc105().impl_->root.at_path(ref);
    if (!fact || !fact.is_number())
      fail(key, node_text(*node.node()), "data/tc105.toml has no number at '" + ref + "'");
    v = *fact.value<double>();
  } else if (node.is_number()) {
    v = *node.value<double>();
  } else {
    fail(key, node_text(*node.node()), "expected a number" + (unit.empty() ? "" : " in " + unit));
  }
  if (!b.contains(v)) fail(key, fmt_num(v), b.describe() + (unit.empty() ? "" : " (" + unit + ")"));
  impl_->record(key, toml::value<double>(v));
  return v;
}

double Config::number(const std::string& key, double def, Bounds b, const std::string& unit) {
  if (!has(key)) {
    impl_->known.insert(key);
    impl_->record(key, toml::value<double>(def));
    return def;
  }
  return number(key, b, unit);
}

std::int64_t Config::integer(const std::string& key, std::int64_t def, std::int64_t lo,
                             std::int64_t hi) {
  impl_->known.insert(key);
  auto node = impl_->root.at_path(key);
  std::int64_t v = def;
  if (node) {
    if (node.is_string()) {
      const std::string s = node.as_string()->get();
      if (s.rfind("tc105:", 0) == 0) {
        auto fact = tc105().impl_->root.at_path(s.substr(6));
        if (!fact || !fact.is_integer())
          fail(key, node_text(*node.node()), "data/tc105.toml has no integer at '" + s.substr(6) + "'");
        v = *fact.value<std::int64_t>();
      } else {
        fail(key, node_text(*node.node()), "expected an integer");
      }
    } else if (!node.is_integer()) {
      fail(key, node_text(*node.node()), "expected an integer");
    } else {
      v = *node.value<std::int64_t>();
    }
  }
  if (v < lo || v > hi)
    fail(key, std::to_string(v),
         "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  impl_->record(key, toml::value<std::int64_t>(v));
  return v;
}

bool Config::boolean(const std::string& key, bool def) {
  impl_->known.insert(key);
  auto node = impl_->root.at_path(key);
  bool v = def;
  if (node) {
    if (!node.is_boolean()) fail(key, node_text(*node.node()), "expected true or false");
    v = node.as_boolean()->get();
  }
  impl_->record(key, toml::value<bool>(v));
  return v;
}

std::string Config::choice(const std::string& key, const std::string& def,
                           const std::vector<std::string>& allowed) {
  impl_->known.insert(key);
  auto node = impl_->root.at_path(key);
  std::string v = def;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  if (node) {
    if (!node.is_string()) fail(key, node_text(*node.node()), "expected one of: " + list);
    v = node.as_string()->get();
  }
  bool found = false;
  for (const auto& a : allowed) found = found || a == v;
  if (!found) fail(key, "\"" + v + "\"", "allowed values: " + list);
  impl_->record(key, toml::value<std::string>(v));
  return v;
}

std::string Config::text(const std::string& key, const std::string& def) {
  impl_->known.insert(key);
  auto node = impl_->root.at_path(key);
  std::string v = def;
  if (node) {
    if (!node.is_string()) fail(key, node_text(*node.node()), "expected a string");
    v = node.as_string()->get();
  }
  impl_->record(key, toml::value<std::string>(v));
  return v;
}

namespace {
bool read_vec3(const toml::node& n, Vec3& out) {
  const toml::array* a = n.as_array();
  if (!a || a->size() != 3) return false;
  for (std::size_t i = 0; i < 3; ++i) {
    auto d = (*a)[i].value<double>();
    if (!d || !std::isfinite(*d)) return false;
    out[static_cast<Eigen::Index>(i)] = *d;
  }
  return true;
}
toml::array to_array(const Vec3& v) { return toml::array{v.x(), v.y(), v.z()}; }
}  // namespace

Vec3 Config::vec3(const std::string& key, const Vec3& def) {
  impl_->known.insert(key);
  auto node = impl_->root.at_path(key);
  Vec3 v = def;
  if (node && !read_vec3(*node.node(), v))
    fail(key, node_text(*node.node()), "expected three finite numbers [x, y, z]");
  impl_->record(key, to_array(v));
  return v;
}

std::vector<Vec3> Config::vec3_list(const std::string& key) {
  impl_->known.insert(key);
  auto node = impl_->root.at_path(key);
  if (!node) fail(key, "", "is required (a list of [x, y, z])");
  toml::node_view<toml::node> src = node;
  if (node.is_string()) {
    const std::string s = node.as_string()->get();
    if (s.rfind("tc105:", 0) != 0)
      fail(key, node_text(*node.node()), "expected a list of [x, y, z] or \"tc105:<table.key>\"");
    src = tc105().impl_->root.at_path(s.substr(6));
    if (!src) fail(key, node_text(*node.node()), "data/tc105.toml has no entry '" + s.substr(6) + "'");
  }
  const toml::array* a = src.as_array();
  if (!a || a->empty()) fail(key, node_text(*node.node()), "expected a non-empty list of [x, y, z]");
  std::vector<Vec3> out;
  toml::array rec;
  for (const auto& e : *a) {
    Vec3 v;
    if (!read_vec3(e, v)) fail(key, node_text(e), "each entry must be three finite numbers [x, y, z]");
    out.push_back(v);
    rec.push_back(to_array(v));
  }
  impl_->record(key, std::move(rec));
  return out;
}

std::vector<double> Config::number_list(const std::string& key, Bounds b) {
  impl_->known.insert(key);
  auto node = impl_->root.at_path(key);
  std::vector<double> out;
  if (!node) return out;
  const toml::array* a = node.as_array();
  if (!a) fail(key, node_text(*node.node()), "expected a list of numbers");
  toml::array rec;
  for (const auto& e : *a) {
    auto d = e.value<double>();
    if (!d || !b.contains(*d)) fail(key, node_text(e), "each entry " + b.describe());
    out.push_back(*d);
    rec.push_back(*d);
  }
  impl_->record(key, std::move(rec));
  return out;
}

std::vector<std::string> Config::text_list(const std::string& key) {
  std::vector<std::string> out;
  const toml::array* a = impl_->list_at(*this, key, "a list of strings [\"...\", ...]");
  if (!a) return out;
  toml::array rec;
  for (const auto& e : *a) {
    if (!e.is_string()) fail(key, node_text(e), "each entry must be a string");
    out.push_back(e.as_string()->get());
    rec.push_back(out.back());
  }
  impl_->record(key, std::move(rec));
  return out;
}

std::vector<std::int64_t> Config::integer_list(const std::string& key, std::int64_t lo,
                                               std::int64_t hi) {
  std::vector<std::int64_t> out;
  const toml::array* a = impl_->list_at(*this, key, "a list of integers");
  if (!a) return out;
  toml::array rec;
  for (const auto& e : *a) {
    const auto v = e.value<std::int64_t>();
    if (!e.is_integer() || !v || *v < lo || *v > hi)
      fail(key, node_text(e), "each entry an integer in [" + std::to_string(lo) + ", " +
                                  std::to_string(hi) + "]");
    out.push_back(*v);
    rec.push_back(*v);
  }
  impl_->record(key, std::move(rec));
  return out;
}

std::size_t Config::table_array_size(const std::string& key) {
  auto node = impl_->root.at_path(key);
  if (!node) return 0;
  const toml::array* a = node.as_array();
  if (!a || !a->is_array_of_tables())
    fail(key, node_text(*node.node()), "expected an array of tables ([[" + key + "]])");
  return a->size();
}

void Config::mark_known(const std::string& key) { impl_->known.insert(key); }

void Config::mark_known_from(const Config& other, const std::string& prefix) {
  for (const auto& k : other.impl_->known)
    if (k.rfind(prefix, 0) == 0) impl_->known.insert(k);
}

void Config::check_unknown_keys() const {
  // Walk every leaf; report the first one never asked for.
  std::function<void(const toml::table&, const std::string&)> walk;
  walk = [&](const toml::table& t, const std::string& prefix) {
    for (auto&& [k, v] : t) {
      const std::string name(k.str());
      const std::string path = prefix.empty() ? name : prefix + "." + name;
      // A quoted key like "contact.normal" = ... is one key with a dot in its name, not the
      // nested key contact.normal: refuse it rather than let it pass for the real one.
      if (name.empty() || name.find_first_of(".[]\"' \t") != std::string::npos)
        throw ConfigError(impl_->where(path), "\"" + name + "\"", node_text(v),
                          "a quoted key with '.', brackets, quotes or spaces in its name is not a "
                          "key of a case file; write the dotted key without quotes (a.b = ...) or "
                          "a table [a]");
      if (impl_->known.count(path)) continue;
      if (const toml::table* sub = v.as_table()) {
        if (sub->empty()) {
          // An empty table is unknown unless some key below it is known.
          bool used = false;
          for (const auto& kk : impl_->known) used = used || kk.rfind(path + ".", 0) == 0;
          if (!used)
            throw ConfigError(impl_->where(path), path, "(an empty table)",
                              "unknown table (a typo of a table name?)");
        }
        walk(*sub, path);
        continue;
      }
      if (const toml::array* arr = v.as_array(); arr && arr->is_array_of_tables() && !arr->empty()) {
        for (std::size_t i = 0; i < arr->size(); ++i)
          walk(*(*arr)[i].as_table(), path + "[" + std::to_string(i) + "]");
        continue;
      }
      // Unknown leaf: list the keys known in this table.
      std::string allowed;
      const std::string want = prefix.empty() ? "" : prefix + ".";
      std::set<std::string> names;
      for (const auto& kk : impl_->known) {
        std::string norm = kk;
        if (!want.empty()) {
          // compare ignoring array indices: a[0].b and a[1].b share the allowed list
          if (norm.rfind(want, 0) != 0) continue;
          norm = norm.substr(want.size());
        }
        auto dot = norm.find('.');
        names.insert(dot == std::string::npos ? norm : norm.substr(0, dot));
      }
      for (const auto& n : names) allowed += (allowed.empty() ? "" : ", ") + n;
      throw ConfigError(impl_->where(path), path, node_text(v),
                        "unknown key" + (allowed.empty() ? std::string(" (this table takes no keys)")
                                                         : "; allowed here: " + allowed));
    }
  };
  walk(impl_->root, "");
}

std::string Config::resolved_toml() const {
  std::ostringstream s;
  s << impl_->resolved;
  return s.str();
}

std::string Config::table_toml(const std::string& table) const {
  const toml::table* t = impl_->root.at_path(table).as_table();
  if (!t) return "";
  std::ostringstream s;
  s << *t;
  return s.str();
}

const Config& Config::tc105() {
  static const Config facts = Config::from_string(tc105_toml_text(), "data/tc105.toml");
  return facts;
}

}  // namespace ss
