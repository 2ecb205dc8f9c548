// SPEC.md and the protocol library agree on every name and number a client writer reads off the
// spec's tables: the message types of §5, each message's fields (the codec's field schema,
// wire_schema.h), the enumerations under §5, and the error codes of §7. The spec is parsed here (not
// copied), so a type, field, value or code added to one side only fails this test.
#include <algorithm>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "protocol/wire_schema.h"
#include "protocol_test_util.h"

namespace envmap::protocol {
namespace {

#define ENVMAP_SPEC_PATH ENVMAP_SOURCE_DIR "/protocol/SPEC.md"

std::string read_spec() {
  std::ifstream in(ENVMAP_SPEC_PATH);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The lines of the section whose heading starts with `heading` ("## 5.", "## 7."), up to the next
// heading of the same level.
std::vector<std::string> section_lines(const std::string& spec, const std::string& heading) {
  std::vector<std::string> lines;
  std::istringstream in(spec);
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("## ", 0) == 0)
      inside = line.rfind(heading, 0) == 0;
    else if (inside)
      lines.push_back(line);
  }
  return lines;
}

class SpecTables : public ::testing::Test {
 protected:
  void SetUp() override {
    spec_ = read_spec();
    ASSERT_FALSE(spec_.empty()) << "cannot read " << ENVMAP_SPEC_PATH;
  }
  std::string spec_;
};

TEST_F(SpecTables, MessageTypesMatchSection5) {
  // | 0x0005 | render | → daemon | 64 | frame |   (a "(v2)" after the name marks version 2 types)
  // The direction column and the version marker are checked against message_table.h's rows too.
  const std::regex row(R"(^\| 0x([0-9A-F]{4}) \| ([a-z_]+)( \(v2\))? \| → (daemon|client))");
  struct Listed {
    std::string name;
    uint32_t since = 1;
    bool request = false;
  };
  std::map<uint16_t, Listed> listed;
  for (const std::string& line : section_lines(spec_, "## 5.")) {
    std::smatch m;
    if (!std::regex_search(line, m, row)) continue;
    const auto type = static_cast<uint16_t>(std::stoul(m[1].str(), nullptr, 16));
    const Listed entry{m[2].str(), m[3].matched ? 2u : 1u, m[4].str() == "daemon"};
    EXPECT_TRUE(listed.emplace(type, entry).second) << "listed twice: " << line;
  }
  ASSERT_GE(listed.size(), 20u) << "the §5 message table was not found";
  for (const auto& [type, entry] : listed) {
    EXPECT_TRUE(is_known_message_type(type)) << entry.name;
    EXPECT_EQ(message_type_name(static_cast<MessageType>(type)), entry.name) << std::hex << type;
    EXPECT_EQ(message_first_version(static_cast<MessageType>(type)), entry.since) << entry.name;
    EXPECT_EQ(is_request_type(type), entry.request) << entry.name;
  }
  size_t known = 0;
  for (uint32_t type = 0; type <= 0xFFFF; ++type) known += is_known_message_type(static_cast<uint16_t>(type)) ? 1 : 0;
  EXPECT_EQ(known, listed.size()) << "the library knows a type that §5 does not list";
}

TEST_F(SpecTables, ErrorCodesMatchSection7) {
  // | 45 | over_budget | v2: ... |
  const std::regex row(R"(^\| (\d+) \| ([a-z_]+) \|)");
  std::map<uint32_t, std::string> listed;
  for (const std::string& line : section_lines(spec_, "## 7.")) {
    std::smatch m;
    if (std::regex_search(line, m, row)) listed.emplace(static_cast<uint32_t>(std::stoul(m[1].str())), m[2].str());
  }
  ASSERT_GE(listed.size(), 20u) << "the §7 code table was not found";
  for (const auto& [code, name] : listed) {
    EXPECT_TRUE(is_known_error_code(code)) << code;
    EXPECT_EQ(error_code_name(static_cast<ErrorCode>(code)), name) << code;
    // §7's classes: 1-15 framing, 16-31 message, 32-63 request.
    EXPECT_EQ(is_framing_error(static_cast<ErrorCode>(code)), code >= 1 && code <= 15) << name;
  }
  size_t known = 0;
  for (uint32_t code = 0; code < 256; ++code) known += is_known_error_code(code) ? 1 : 0;
  EXPECT_EQ(known, listed.size()) << "the library knows a code that §7 does not list";
}

// The values of one enumeration row of §5's enum table: "| image_format | 0 `raw-rgba8` (...), 1 `png` ..."
std::map<uint32_t, std::string> enum_row(const std::string& spec, const std::string& enum_name) {
  std::map<uint32_t, std::string> values;
  for (const std::string& line : section_lines(spec, "## 5.")) {
    // "| image_format | ..." or, for a version 2 enumeration, "| backend_request (v2) | ...".
    std::string head = "| " + enum_name + " |";
    if (line.rfind(head, 0) != 0) head = "| " + enum_name + " (v2) |";
    if (line.rfind(head, 0) != 0) head = "| " + enum_name + " (v3) |";
    if (line.rfind(head, 0) != 0) head = "| " + enum_name + " (v4) |";
    if (line.rfind(head, 0) != 0) continue;
    const std::regex value(R"((\d+) `([^`]+)`)");
    const std::string cells = line.substr(head.size());
    for (std::sregex_iterator it(cells.begin(), cells.end(), value), end; it != end; ++it) {
      values.emplace(static_cast<uint32_t>(std::stoul((*it)[1].str())), (*it)[2].str());
    }
  }
  return values;
}

template <typename Enum, typename NameOf>
void expect_enum_matches(const std::string& spec, const std::string& enum_name, NameOf name_of) {
  const std::map<uint32_t, std::string> listed = enum_row(spec, enum_name);
  ASSERT_FALSE(listed.empty()) << enum_name << " is not in §5's enum table";
  for (const auto& [value, name] : listed)
    EXPECT_EQ(name_of(static_cast<Enum>(value)), name) << enum_name << " " << value;
  // Values are dense from 0: the one after the last listed has no name.
  EXPECT_EQ(name_of(static_cast<Enum>(listed.rbegin()->first + 1)), std::string_view("unknown"))
      << enum_name << " has an unlisted value";
  EXPECT_EQ(listed.rbegin()->first + 1, listed.size()) << enum_name << " skips a value";
}

TEST_F(SpecTables, EnumerationsMatchSection5) {
  expect_enum_matches<RenderMode>(spec_, "render_mode", render_mode_name);
  expect_enum_matches<ImageFormat>(spec_, "image_format", image_format_name);
  expect_enum_matches<Backend>(spec_, "backend", backend_name);
  expect_enum_matches<BackendRequest>(spec_, "backend_request", backend_request_name);
  expect_enum_matches<AtlasLayout>(spec_, "atlas_layout", atlas_layout_name);
  expect_enum_matches<TextureFilter>(spec_, "texture_filter", texture_filter_name);
  expect_enum_matches<QualityPreset>(spec_, "quality_preset", quality_preset_name);
  expect_enum_matches<Projection>(spec_, "projection", projection_name);
}

// One row of a §5 field table, as the codec's schema describes a field.
struct SpecField {
  std::string name;
  std::string type;
  uint32_t offset = 0;
  uint32_t since = 0;
  friend bool operator==(const SpecField&, const SpecField&) = default;
};
std::ostream& operator<<(std::ostream& out, const SpecField& f) {
  return out << f.offset << " " << f.type << " " << f.name << " since " << f.since;
}

// The field tables of §5 by message name. A table ("| offset | type | field | ...") belongs to the
// messages a label line just before it names in backticks ("`atlas`:", "`ping` and `pong`:"),
// else to the message of its section's heading ("### 5.6 render (0x0005) → frame"). A row whose
// offset is "32 + 8·f" and field "faces[f]...." stands for f = 0..5. A rule that says "version N
// only" or starts "vN:" marks a field version N appended.
std::map<std::string, std::vector<std::vector<SpecField>>> field_tables(const std::string& spec) {
  std::map<std::string, std::vector<std::vector<SpecField>>> tables;
  const std::regex heading(R"(^### 5\.\d+ ([a-z_]+) )");
  const std::regex label(R"(^`([a-z_]+)`(?: and `([a-z_]+)`)?[^`]*:$)");
  const std::regex row(R"(^\| (\d+)(?: \+ (\d+)·f)? \| ([a-z0-9]+) \| ([a-z0-9_\[\].]+) \| ?(.*)\|$)");
  const std::regex since(R"(version (\d) only|^v(\d):)");
  std::vector<std::string> owners;   // the current heading's message, or a label's
  std::vector<std::string> current;  // the messages the table being read belongs to
  std::string previous;              // the last non-blank line
  for (const std::string& line : section_lines(spec, "## 5.")) {
    std::smatch m;
    if (std::regex_search(line, m, heading)) owners = {m[1].str()};
    if (line.rfind("| offset | type | field |", 0) == 0) {
      current = owners;
      if (std::regex_search(previous, m, label)) {
        current = {m[1].str()};
        if (m[2].matched) current.push_back(m[2].str());
      }
      for (const std::string& owner : current) tables[owner].emplace_back();
    } else if (line.rfind("|", 0) != 0) {
      current.clear();
    } else if (!current.empty() && std::regex_search(line, m, row)) {
      SpecField f{m[4].str(), m[3].str(), static_cast<uint32_t>(std::stoul(m[1].str())), 0};
      std::smatch v;
      const std::string rule = m[5].str();
      if (std::regex_search(rule, v, since)) f.since = static_cast<uint32_t>(std::stoul(v[v[1].matched ? 1 : 2].str()));
      const uint32_t stride = m[2].matched ? static_cast<uint32_t>(std::stoul(m[2].str())) : 0;
      for (uint32_t i = 0; i < (stride ? 6u : 1u); ++i) {
        SpecField expanded = f;
        expanded.offset += stride * i;
        if (stride) expanded.name.replace(expanded.name.find("[f]"), 3, "[" + std::to_string(i) + "]");
        for (const std::string& owner : current) tables[owner].back().push_back(expanded);
      }
    }
    if (!line.empty()) previous = line;
  }
  // Rows in offset order (the faces[f] rows expand in two strides).
  for (auto& [owner, owned] : tables)
    for (std::vector<SpecField>& table : owned)
      std::stable_sort(table.begin(), table.end(),
                       [](const SpecField& a, const SpecField& b) { return a.offset < b.offset; });
  return tables;
}

TEST_F(SpecTables, FieldsMatchEachMessagesTable) {
  const std::map<std::string, std::vector<std::vector<SpecField>>> tables = field_tables(spec_);
  ASSERT_GE(tables.size(), 15u) << "§5's field tables were not found";
  size_t checked = 0;
  for (uint32_t value = 0; value <= 0xFFFF; ++value) {
    if (!is_known_message_type(static_cast<uint16_t>(value))) continue;
    const auto type = static_cast<MessageType>(value);
    const std::string name(message_type_name(type));
    if (!has_wire_schema(type)) continue;
    std::vector<SpecField> schema;
    for (const WireField& f : wire_fields(type))
      schema.push_back({std::string(f.name), std::string(wire_type_name(f.type)), f.offset, f.since});
    const auto table = tables.find(name);
    if (schema.empty()) {
      EXPECT_EQ(table, tables.end()) << name << " has an empty body but a field table";
      continue;
    }
    ASSERT_NE(table, tables.end()) << name << " has fields but no table in §5";
    ASSERT_EQ(table->second.size(), 1u) << name << " has more than one field table in §5";
    EXPECT_EQ(table->second.front(), schema) << name << ": SPEC.md's table and message_schema.h differ";
    ++checked;
  }
  EXPECT_GE(checked, 17u);
}

TEST_F(SpecTables, FixedBodySizesMatchSection5) {
  // | 0x0005 | render | → daemon | 64 (v3: 80, v4: 96) | frame |   (a "+ tail" after a size is ignored)
  const std::regex row(
      R"(^\| 0x([0-9A-F]{4}) \| [a-z_]+(?: \(v2\))? \| [^|]+\| (\d+)(?: \+ tail)?(?: \(([^)]*)\))? \|)");
  const std::regex later(R"(v(\d): (\d+))");
  size_t checked = 0;
  for (const std::string& line : section_lines(spec_, "## 5.")) {
    std::smatch m;
    if (!std::regex_search(line, m, row)) continue;
    const auto type = static_cast<MessageType>(std::stoul(m[1].str(), nullptr, 16));
    if (!has_wire_schema(type)) continue;
    const uint32_t first = message_first_version(type);
    EXPECT_EQ(fixed_body_size(type, first), std::stoul(m[2].str())) << message_type_name(type);
    // Every layout's fixed part ends aligned (§2), so that a tail section starts on a multiple of 8.
    for (uint32_t version = first; version <= kMaxProtocolVersion; ++version)
      EXPECT_EQ(fixed_body_size(type, version) % 8, 0u) << message_type_name(type) << " at version " << version;
    // Each later layout listed ("v3: 80, v4: 96") has its size; the newest listed is the newest's.
    uint32_t newest_listed = first;
    size_t newest_size = fixed_body_size(type, first);
    const std::string later_sizes = m[3].matched ? m[3].str() : "";
    for (std::sregex_iterator it(later_sizes.begin(), later_sizes.end(), later), end; it != end; ++it) {
      newest_listed = static_cast<uint32_t>(std::stoul((*it)[1].str()));
      newest_size = std::stoul((*it)[2].str());
      EXPECT_EQ(fixed_body_size(type, newest_listed), newest_size)
          << message_type_name(type) << " at version " << newest_listed;
    }
    EXPECT_EQ(fixed_body_size(type, kMaxProtocolVersion), newest_size)
        << message_type_name(type) << ": a layout after version " << newest_listed << " is not listed";
    ++checked;
  }
  EXPECT_GE(checked, 20u);
}

}  // namespace
}  // namespace envmap::protocol
