#include "tangled/knot/laurent.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

#include "tangled/core/error.h"

namespace tangled::knot {

namespace {

[[noreturn]] void Overflow() {
  throw Error("polynomial coefficient overflows 64 bits (diagram too large)");
}

std::int64_t Add(std::int64_t a, std::int64_t b) {
  std::int64_t r;
  if (__builtin_add_overflow(a, b, &r)) Overflow();
  return r;
}

std::int64_t Mul(std::int64_t a, std::int64_t b) {
  std::int64_t r;
  if (__builtin_mul_overflow(a, b, &r)) Overflow();
  return r;
}

}  // namespace

Laurent::Laurent(std::int64_t constant) : lowest_(0), coefficients_{constant} { Trim(); }

Laurent::Laurent(int lowest_power, std::vector<std::int64_t> coefficients)
    : lowest_(lowest_power), coefficients_(std::move(coefficients)) {
  Trim();
}

Laurent Laurent::Monomial(std::int64_t coefficient, int power) {
  return Laurent(power, {coefficient});
}

void Laurent::Trim() {
  std::size_t first = 0;
  while (first < coefficients_.size() && coefficients_[first] == 0) ++first;
  if (first == coefficients_.size()) {
    coefficients_.clear();
    lowest_ = 0;
    return;
  }
  std::size_t last = coefficients_.size();
  while (coefficients_[last - 1] == 0) --last;
  if (first > 0 || last < coefficients_.size()) {
    coefficients_ =
        std::vector<std::int64_t>(coefficients_.begin() + first, coefficients_.begin() + last);
  }
  lowest_ += static_cast<int>(first);
}

std::int64_t Laurent::Coefficient(int power) const {
  const int i = power - lowest_;
  if (i < 0 || i >= static_cast<int>(coefficients_.size())) return 0;
  return coefficients_[i];
}

std::int64_t Laurent::ValueAtOne() const {
  std::int64_t s = 0;
  for (std::int64_t c : coefficients_) s = Add(s, c);
  return s;
}

Laurent Laurent::operator+(const Laurent& o) const {
  if (IsZero()) return o;
  if (o.IsZero()) return *this;
  const int lo = std::min(lowest_, o.lowest_);
  const int hi = std::max(HighestPower(), o.HighestPower());
  std::vector<std::int64_t> c(hi - lo + 1, 0);
  for (std::size_t i = 0; i < coefficients_.size(); ++i) c[lowest_ - lo + i] = coefficients_[i];
  for (std::size_t i = 0; i < o.coefficients_.size(); ++i) {
    auto& x = c[o.lowest_ - lo + i];
    x = Add(x, o.coefficients_[i]);
  }
  return Laurent(lo, std::move(c));
}

Laurent Laurent::operator-() const {
  Laurent r = *this;
  for (auto& c : r.coefficients_) {
    if (c == INT64_MIN) Overflow();
    c = -c;
  }
  return r;
}

Laurent Laurent::operator-(const Laurent& o) const { return *this + (-o); }

Laurent Laurent::operator*(const Laurent& o) const {
  if (IsZero() || o.IsZero()) return Laurent();
  std::vector<std::int64_t> c(coefficients_.size() + o.coefficients_.size() - 1, 0);
  for (std::size_t i = 0; i < coefficients_.size(); ++i) {
    if (coefficients_[i] == 0) continue;
    for (std::size_t j = 0; j < o.coefficients_.size(); ++j) {
      c[i + j] = Add(c[i + j], Mul(coefficients_[i], o.coefficients_[j]));
    }
  }
  return Laurent(lowest_ + o.lowest_, std::move(c));
}

bool Laurent::DivideExactly(const Laurent& divisor, Laurent* q) const {
  if (divisor.IsZero()) return false;
  if (IsZero()) {
    *q = Laurent();
    return true;
  }
  const int na = static_cast<int>(coefficients_.size());
  const int nb = static_cast<int>(divisor.coefficients_.size());
  if (na < nb) return false;
  std::vector<std::int64_t> rem = coefficients_;
  std::vector<std::int64_t> quot(na - nb + 1, 0);
  const std::int64_t lead = divisor.coefficients_.back();
  for (int i = na - nb; i >= 0; --i) {
    const std::int64_t top = rem[i + nb - 1];
    if (top == 0) continue;
    if (top % lead != 0) return false;
    const std::int64_t f = top / lead;
    quot[i] = f;
    for (int j = 0; j < nb; ++j) rem[i + j] = Add(rem[i + j], -Mul(f, divisor.coefficients_[j]));
  }
  for (std::int64_t r : rem)
    if (r != 0) return false;
  *q = Laurent(lowest_ - divisor.lowest_, std::move(quot));
  return true;
}

Laurent Laurent::Shifted(int k) const {
  Laurent r = *this;
  if (!r.IsZero()) r.lowest_ += k;
  return r;
}

Laurent Laurent::InverseVariable() const {
  if (IsZero()) return *this;
  std::vector<std::int64_t> c(coefficients_.rbegin(), coefficients_.rend());
  return Laurent(-HighestPower(), std::move(c));
}

Laurent Laurent::Normalised() const {
  if (IsZero()) return *this;
  Laurent r = Shifted(-lowest_);
  if (r.ValueAtOne() < 0) r = -r;
  return r;
}

std::string Laurent::ToString(const std::string& var) const {
  if (IsZero()) return "0";
  std::string out;
  for (int i = 0; i < static_cast<int>(coefficients_.size()); ++i) {
    const std::int64_t c = coefficients_[i];
    if (c == 0) continue;
    const int p = lowest_ + i;
    const std::uint64_t mag =
        c < 0 ? static_cast<std::uint64_t>(-(c + 1)) + 1 : static_cast<std::uint64_t>(c);
    if (out.empty()) {
      if (c < 0) out += "-";
    } else {
      out += c < 0 ? " - " : " + ";
    }
    if (p == 0) {
      out += std::to_string(mag);
      continue;
    }
    if (mag != 1) out += std::to_string(mag);
    out += var;
    if (p != 1) {
      out += '^';
      out += std::to_string(p);
    }
  }
  return out;
}

Laurent ParseLaurent(const std::string& text) {
  std::string s;
  for (char ch : text)
    if (!std::isspace(static_cast<unsigned char>(ch))) s += ch;
  if (s.empty()) throw Error("polynomial: empty text");
  Laurent result;
  std::size_t i = 0;
  auto fail = [&](const std::string& what) {
    return Error("polynomial '" + text + "': " + what + " at character " + std::to_string(i + 1));
  };
  auto read_int = [&](long long* v) {
    const std::size_t start = i;
    long long x = 0;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
      x = x * 10 + (s[i] - '0');
      if (x > 1000000000000LL) throw fail("number too large");
      ++i;
    }
    if (i == start) return false;
    *v = x;
    return true;
  };
  while (i < s.size()) {
    int sign = 1;
    if (s[i] == '+' || s[i] == '-') {
      sign = s[i] == '-' ? -1 : 1;
      ++i;
    } else if (i != 0) {
      throw fail("expected + or -");
    }
    long long coeff = 1;
    bool has_coeff = read_int(&coeff);
    int power = 0;
    bool has_var = false;
    if (has_coeff && i < s.size() && s[i] == '*') ++i;
    if (i < s.size() && (s[i] == 't' || s[i] == 'q' || s[i] == 'x')) {
      has_var = true;
      ++i;
      power = 1;
      if (i < s.size() && s[i] == '^') {
        ++i;
        bool paren = i < s.size() && s[i] == '(';
        if (paren) ++i;
        int psign = 1;
        if (i < s.size() && (s[i] == '-' || s[i] == '+')) psign = s[i++] == '-' ? -1 : 1;
        long long p;
        if (!read_int(&p)) throw fail("expected an exponent");
        if (p > 100000) throw fail("exponent too large");
        power = static_cast<int>(psign * p);
        if (paren) {
          if (i >= s.size() || s[i] != ')') throw fail("expected ')'");
          ++i;
        }
      }
    }
    if (!has_coeff && !has_var) throw fail("expected a term");
    result = result + Laurent::Monomial(sign * coeff, power);
  }
  return result;
}

}  // namespace tangled::knot
