// Small string helpers shared by the parsers.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace slamdb {

std::string Trim(std::string_view s);
// Splits on any run of the characters in `delims`; no empty fields.
std::vector<std::string> SplitFields(std::string_view s,
                                     std::string_view delims = " \t\r\n,");
bool StartsWith(std::string_view s, std::string_view prefix);
bool EndsWith(std::string_view s, std::string_view suffix);
std::string ToLower(std::string_view s);

// Strict numeric parsing: the whole string (after trimming) must be a finite
// number; "nan", "inf", "1.0x" and "" give nullopt.
std::optional<double> ParseFiniteDouble(std::string_view s);
std::optional<long long> ParseInt(std::string_view s);

// printf-style text of one optional value ("%.1f"), "n/a" when absent.
std::string FormatOptional(const char* format, std::optional<double> v);

}  // namespace slamdb
