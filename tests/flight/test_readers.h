// Tolerant readers for the tests: a tiny XML parser (elements, attributes, text; comments and
// declarations skipped), a reader of stored ZIP archives, CSV lines.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace offsite {
namespace testing_flight {

struct XmlNode {
  std::string tag;
  std::map<std::string, std::string> attributes;
  std::string text;
  std::vector<std::unique_ptr<XmlNode>> children;
  const XmlNode* Child(const std::string& t) const {
    for (const auto& c : children)
      if (c->tag == t) return c.get();
    return nullptr;
  }
  std::vector<const XmlNode*> All(const std::string& t) const {
    std::vector<const XmlNode*> out;
    for (const auto& c : children)
      if (c->tag == t) out.push_back(c.get());
    return out;
  }
  // Every descendant with tag t, depth first.
  void Find(const std::string& t, std::vector<const XmlNode*>* out) const {
    for (const auto& c : children) {
      if (c->tag == t) out->push_back(c.get());
      c->Find(t, out);
    }
  }
  std::string ChildText(const std::string& t) const {
    const XmlNode* c = Child(t);
    if (!c) throw std::runtime_error("xml: <" + tag + "> has no <" + t + ">");
    return c->text;
  }
};

inline std::string XmlUnescape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '&') {
      out += s[i];
      continue;
    }
    const size_t e = s.find(';', i);
    const std::string ent = s.substr(i + 1, e - i - 1);
    out += ent == "amp" ? "&" : ent == "lt" ? "<" : ent == "gt" ? ">" : ent == "quot" ? "\"" : "'";
    i = e;
  }
  return out;
}

inline std::unique_ptr<XmlNode> ParseXml(const std::string& s) {
  auto root = std::make_unique<XmlNode>();
  std::vector<XmlNode*> stack{root.get()};
  size_t i = 0;
  while (i < s.size()) {
    if (s[i] != '<') {
      const size_t e = s.find('<', i);
      stack.back()->text += XmlUnescape(s.substr(i, e - i));
      i = e;
      continue;
    }
    if (s.compare(i, 4, "<!--") == 0) {
      i = s.find("-->", i) + 3;
      continue;
    }
    if (s.compare(i, 2, "<?") == 0) {
      i = s.find("?>", i) + 2;
      continue;
    }
    const size_t e = s.find('>', i);
    if (e == std::string::npos) throw std::runtime_error("xml: unterminated tag");
    std::string inner = s.substr(i + 1, e - i - 1);
    i = e + 1;
    if (inner[0] == '/') {
      if (stack.size() < 2 || stack.back()->tag != inner.substr(1))
        throw std::runtime_error("xml: mismatched </" + inner.substr(1) + ">");
      stack.pop_back();
      continue;
    }
    const bool self_closing = inner.back() == '/';
    if (self_closing) inner.pop_back();
    auto node = std::make_unique<XmlNode>();
    std::istringstream is(inner);
    is >> node->tag;
    std::string rest((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
    for (size_t p = 0; (p = rest.find('=', p)) != std::string::npos;) {
      size_t k = rest.find_last_of(" \t\n", p);
      const std::string key = rest.substr(k == std::string::npos ? 0 : k + 1, p - (k == std::string::npos ? 0 : k + 1));
      const size_t q0 = rest.find('"', p), q1 = rest.find('"', q0 + 1);
      node->attributes[key] = XmlUnescape(rest.substr(q0 + 1, q1 - q0 - 1));
      p = q1 + 1;
    }
    XmlNode* raw = node.get();
    stack.back()->children.push_back(std::move(node));
    if (!self_closing) stack.push_back(raw);
  }
  if (stack.size() != 1) throw std::runtime_error("xml: unclosed <" + stack.back()->tag + ">");
  return root;
}

inline uint32_t Le32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
  return v;
}
inline uint32_t Le16(const std::string& s, size_t at) {
  return static_cast<unsigned char>(s[at]) | (static_cast<unsigned char>(s[at + 1]) << 8);
}

// Entries of a ZIP made of stored (method 0) members, read from the local headers.
inline std::map<std::string, std::string> ReadStoredZip(const std::string& zip) {
  std::map<std::string, std::string> out;
  size_t at = 0;
  while (at + 30 <= zip.size() && Le32(zip, at) == 0x04034b50) {
    if (Le16(zip, at + 8) != 0) throw std::runtime_error("zip: entry not stored");
    const uint32_t size = Le32(zip, at + 18);
    const uint32_t name_len = Le16(zip, at + 26), extra_len = Le16(zip, at + 28);
    const std::string name = zip.substr(at + 30, name_len);
    out[name] = zip.substr(at + 30 + name_len + extra_len, size);
    at += 30 + name_len + extra_len + size;
  }
  return out;
}

inline std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace testing_flight
}  // namespace offsite
