// Reading JSON inputs (model files, datasets' index and truth files, saved episodes) with
// errors that name the file and the field: every failure is a one-line tangled::Error.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#include "tangled/core/error.h"

namespace tangled {

// The JSON document in file `path`. Throws tangled::Error naming the file when it is
// missing, a folder, unreadable (ReadFile's messages) or not valid JSON.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

// Typed access to the fields of a JSON object; every failure names `where` (the file, and
// the path inside it) and the key: "<where>: no \"key\"", "<where>: \"key\" has the wrong
// type or is out of range". The reader refers to `json`, which must outlive it.
class JsonReader {
 public:
  // Throws tangled::Error "<where> is not a JSON object" unless `json` is one.
  JsonReader(const nlohmann::json& json, std::string where) : j_(json), where_(std::move(where)) {
    if (!j_.is_object()) throw Error(where_ + " is not a JSON object");
  }

  const nlohmann::json& Get(const char* key) const {
    if (!j_.contains(key)) throw Error(where_ + ": no \"" + std::string(key) + "\"");
    return j_[key];
  }
  bool Has(const char* key) const { return j_.contains(key); }

  // The field as a bool, a string, an integer type (within its range; std::uint64_t must
  // be unsigned) or a finite double.
  template <typename T>
  T As(const char* key) const {
    const nlohmann::json& v = Get(key);
    bool ok = false;
    if constexpr (std::is_same_v<T, bool>) {
      ok = v.is_boolean();
    } else if constexpr (std::is_same_v<T, std::string>) {
      ok = v.is_string();
    } else if constexpr (std::is_same_v<T, std::uint64_t>) {
      ok = v.is_number_unsigned();
    } else if constexpr (std::is_integral_v<T>) {
      ok = v.is_number_integer() && v.get<std::int64_t>() >= std::numeric_limits<T>::min() &&
           v.get<std::int64_t>() <= std::numeric_limits<T>::max();
    } else {
      ok = v.is_number() && std::isfinite(v.get<double>());
    }
    if (!ok) throw Error(where_ + ": \"" + std::string(key) + "\" has the wrong type or is out of range");
    return v.get<T>();
  }
  // The field as one of `values`, each named by its ToString (found by argument-dependent
  // lookup in the enum's namespace); the error lists the names.
  template <typename E>
  E Enum(const char* key, std::initializer_list<E> values) const {
    const std::string name = As<std::string>(key);
    std::string names;
    for (E value : values) {
      if (name == ToString(value)) return value;
      names += (names.empty() ? "" : ", ") + ToString(value);
    }
    throw Error(where_ + ": \"" + std::string(key) + "\" is '" + name + "', not one of " + names);
  }
  // A field written only since a later version of a file: `fallback` when absent.
  template <typename T>
  T Or(const char* key, T fallback) const {
    return j_.contains(key) ? As<T>(key) : fallback;
  }
  // The field that is an object, read with "<where>.key" in its messages.
  JsonReader Object(const char* key) const { return JsonReader(Get(key), where_ + "." + key); }

  const std::string& where() const { return where_; }

 private:
  const nlohmann::json& j_;
  std::string where_;
};

}  // namespace tangled
