#pragma once
// fill(): every field gets a random non-default value (sequences a random non-zero size; octet sequences
// up to kMaxBytes so large samples fragment). diff(expected, got): "" if equal, else the path and values
// of the first difference.
#include <array>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <fastrtps/utils/fixed_size_string.hpp>

#include "msgs_types.hpp"

namespace msgs_test {

inline constexpr std::size_t kMaxBytes = 100000;   // > 64 KiB: forces fragmentation on the wire
inline constexpr std::size_t kMaxElements = 5;     // struct / number sequences
inline constexpr std::size_t kMaxChars = 40;

template <class T>
std::enable_if_t<std::is_arithmetic_v<T>> fill(T& v, Rng& r) {
  if constexpr (std::is_same_v<T, bool>) {
    v = true;
  } else if constexpr (std::is_same_v<T, char>) {
    v = static_cast<char>('a' + r() % 26);
  } else if constexpr (std::is_integral_v<T>) {
    v = static_cast<T>(1 + r() % std::numeric_limits<T>::max());  // never 0
  } else {
    v = static_cast<T>(std::uniform_real_distribution<double>(1.0, 1e3)(r) * (r() % 2 ? 1 : -1));
  }
}

inline std::string random_text(Rng& r) {
  std::string s(1 + r() % kMaxChars, ' ');
  for (char& c : s) c = static_cast<char>('!' + r() % 94);
  return s;
}
inline void fill(std::string& s, Rng& r) { s = random_text(r); }
template <std::size_t N>
void fill(eprosima::fastrtps::fixed_string<N>& s, Rng& r) { s = random_text(r).substr(0, N); }

template <class T, std::size_t N>
void fill(std::array<T, N>& a, Rng& r) {
  for (T& e : a) fill(e, r);
}
template <class T>
void fill(std::vector<T>& v, Rng& r) {
  const std::size_t max = std::is_same_v<T, uint8_t> ? kMaxBytes : kMaxElements;
  v.resize(1 + r() % max);
  for (std::size_t i = 0; i < v.size(); ++i) {  // by index: std::vector<bool> has no T& elements
    T x{};
    fill(x, r);
    v[i] = x;
  }
}

template <class T>
std::enable_if_t<std::is_arithmetic_v<T>, std::string> diff(const T& a, const T& b, const std::string& p) {
  if (a == b) return "";
  std::ostringstream os;
  os.precision(17);
  os << p << ": expected " << +a << ", got " << +b;
  return os.str();
}
inline std::string diff(const std::string& a, const std::string& b, const std::string& p) {
  return a == b ? "" : p + ": expected \"" + a + "\", got \"" + b + "\"";
}
template <std::size_t N>
std::string diff(const eprosima::fastrtps::fixed_string<N>& a, const eprosima::fastrtps::fixed_string<N>& b,
                 const std::string& p) {
  return diff(a.to_string(), b.to_string(), p);
}
template <class T, std::size_t N>
std::string diff(const std::array<T, N>& a, const std::array<T, N>& b, const std::string& p) {
  for (std::size_t i = 0; i < N; ++i)
    if (auto d = diff(a[i], b[i], p + "[" + std::to_string(i) + "]"); !d.empty()) return d;
  return "";
}
template <class T>
std::string diff(const std::vector<T>& a, const std::vector<T>& b, const std::string& p) {
  if (a == b) return "";
  if (a.size() != b.size())
    return p + ": expected " + std::to_string(a.size()) + " elements, got " + std::to_string(b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    if (auto d = diff(T(a[i]), T(b[i]), p + "[" + std::to_string(i) + "]"); !d.empty()) return d;
  return "";
}

}  // namespace msgs_test
