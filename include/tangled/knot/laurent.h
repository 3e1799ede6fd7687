// Laurent polynomials in one variable with exact 64-bit integer coefficients: the values
// of the Jones and Alexander polynomials. Every operation checks for overflow and throws
// tangled::Error rather than return a wrong coefficient.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tangled::knot {

class Laurent {
 public:
  Laurent() = default;                      // the zero polynomial
  explicit Laurent(std::int64_t constant);  // a constant
  // Σ coefficients[i] t^(lowest_power + i); trailing/leading zeros are trimmed.
  Laurent(int lowest_power, std::vector<std::int64_t> coefficients);
  static Laurent Monomial(std::int64_t coefficient, int power);

  bool IsZero() const { return coefficients_.empty(); }
  // Lowest and highest power with a non-zero coefficient (0 for the zero polynomial).
  int LowestPower() const { return lowest_; }
  int HighestPower() const { return lowest_ + static_cast<int>(coefficients_.size()) - 1; }
  const std::vector<std::int64_t>& Coefficients() const { return coefficients_; }
  std::int64_t Coefficient(int power) const;
  std::int64_t ValueAtOne() const;  // sum of the coefficients

  Laurent operator+(const Laurent& o) const;
  Laurent operator-(const Laurent& o) const;
  Laurent operator-() const;
  Laurent operator*(const Laurent& o) const;
  bool operator==(const Laurent& o) const = default;

  // Exact division: *this = q * divisor with q a Laurent polynomial with integer
  // coefficients; returns false (and leaves q unspecified) if there is no such q.
  bool DivideExactly(const Laurent& divisor, Laurent* q) const;
  Laurent Shifted(int k) const;     // times t^k
  Laurent InverseVariable() const;  // t -> 1/t
  // Normalised: times ±t^k so the lowest power is 0 and the value at t = 1 is >= 0.
  Laurent Normalised() const;

  // "t^-2 - t^-1 + 1 - t + t^2"; "0" for zero. Variable name is `var`.
  std::string ToString(const std::string& var = "t") const;

 private:
  void Trim();
  int lowest_ = 0;
  std::vector<std::int64_t> coefficients_;
};

// Parses a polynomial in t as KnotInfo writes it: "t^(-2)-t^(-1)+ 1-t+ t^2", "2*t^3",
// "-3*t", also "t^-2". Throws tangled::Error naming the problem.
Laurent ParseLaurent(const std::string& text);

}  // namespace tangled::knot
