// A small XML text builder: nested elements with two-space indentation, escaped text.
#pragma once

#include <string>
#include <vector>

namespace offsite {

std::string XmlEscape(const std::string& text);

class XmlWriter {
 public:
  XmlWriter();  // starts with the XML declaration
  void Comment(const std::string& text);  // "--" in text is replaced
  void Open(const std::string& tag, const std::string& attributes = "");
  void Close();  // closes the innermost open element
  void Leaf(const std::string& tag, const std::string& text);
  const std::string& str() const { return out_; }  // valid once every element is closed

 private:
  void Indent();
  std::string out_;
  std::vector<std::string> open_;
};

}  // namespace offsite
