#include "flight/xml_writer.h"

#include "core/error.h"

namespace offsite {

std::string XmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

XmlWriter::XmlWriter() { out_ = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"; }

void XmlWriter::Indent() { out_.append(2 * open_.size(), ' '); }

void XmlWriter::Comment(const std::string& text) {
  std::string t = text;
  for (size_t p; (p = t.find("--")) != std::string::npos;) t.replace(p, 2, "- -");
  Indent();
  out_ += "<!-- " + t + " -->\n";
}

void XmlWriter::Open(const std::string& tag, const std::string& attributes) {
  Indent();
  out_ += "<" + tag + (attributes.empty() ? "" : " " + attributes) + ">\n";
  open_.push_back(tag);
}

void XmlWriter::Close() {
  OFFSITE_CHECK(!open_.empty(), "xml: Close() without an open element");
  const std::string tag = open_.back();
  open_.pop_back();
  Indent();
  out_ += "</" + tag + ">\n";
}

void XmlWriter::Leaf(const std::string& tag, const std::string& text) {
  Indent();
  out_ += "<" + tag + ">" + XmlEscape(text) + "</" + tag + ">\n";
}

}  // namespace offsite
