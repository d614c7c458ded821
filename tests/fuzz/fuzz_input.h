// Shared by the fuzz targets (tests/fuzz/*_fuzz.cc): each target feeds one input to a
// parser a user reaches with a file. A refusal (offsite::Error, whose message names the
// file) is the expected answer to a bad input; anything else escaping the parser (another
// exception, which the command line would print as "error: internal: ...") is a finding and
// aborts, as a crash or a sanitizer report does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace offsite::fuzz {

// The input written to a file of this process's own folder (under /dev/shm when it
// exists) named `name`; returns its path. The folder is reused by every input.
std::string WriteInput(std::string_view bytes, const std::string& name);

// Input split at each line "#@@" into at most `parts` pieces (the rest stay in the last),
// for parsers that read several files of one folder.
std::vector<std::string_view> SplitInput(const uint8_t* data, size_t size, int parts);

// Runs f; returns normally when f returns or throws offsite::Error; aborts naming the
// exception's type and message for any other exception.
template <class F>
void Refusable(const char* target, F&& f);

void AbortOnFinding(const char* target, const char* what, const char* message);

}  // namespace offsite::fuzz

#include "core/error.h"

#include <exception>
#include <typeinfo>

template <class F>
void offsite::fuzz::Refusable(const char* target, F&& f) {
  try {
    f();
  } catch (const offsite::Error&) {
  } catch (const std::exception& e) {
    AbortOnFinding(target, typeid(e).name(), e.what());
  } catch (...) {
    AbortOnFinding(target, "unknown exception", "");
  }
}
