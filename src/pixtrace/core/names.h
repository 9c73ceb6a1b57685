// One name table per enum: parsing, printing and help text all read the same table, so a
// value's name cannot differ between the CLI, the logs and the documentation.
#pragma once

#include <string>
#include <vector>

#include "pixtrace/core/error.h"

namespace pixtrace {

/// One value of an enum with its command-line name and a short description.
template <typename E>
struct NamedValue {
  const char* name;
  E value;
  const char* help;
};

/// "a, b or c": the names of a table, for messages.
template <typename E>
std::string nameList(const std::vector<NamedValue<E>>& table) {
  std::string list;
  for (size_t i = 0; i < table.size(); ++i) {
    if (i > 0) list += i + 1 == table.size() ? " or " : ", ";
    list += table[i].name;
  }
  return list;
}

/// The value named `name`; throws Error "unknown <what> '<name>' (expected ...)" otherwise.
template <typename E>
E parseNamed(const std::vector<NamedValue<E>>& table, const std::string& name, const std::string& what) {
  for (const NamedValue<E>& entry : table)
    if (name == entry.name) return entry.value;
  throw Error("unknown " + what + " '" + name + "' (expected " + nameList(table) + ")");
}

/// The name of `value` in the table (the first entry that has it).
template <typename E>
const char* nameOf(const std::vector<NamedValue<E>>& table, E value) {
  for (const NamedValue<E>& entry : table)
    if (entry.value == value) return entry.name;
  return "?";
}

/// "a: help; b: help": the choices with their descriptions, for --help.
template <typename E>
std::string choicesHelp(const std::vector<NamedValue<E>>& table) {
  std::string text;
  for (const NamedValue<E>& entry : table) text += (text.empty() ? "" : "; ") + std::string(entry.name) + ": " + entry.help;
  return text;
}

}  // namespace pixtrace
