// Knot invariants of closed diagrams, in exact integer arithmetic.
#pragma once

#include "tangled/knot/gauss_code.h"
#include "tangled/knot/laurent.h"

namespace tangled::knot {

// The Kauffman bracket <D> in the variable A (<O> = 1), with
// <X[a,b,c,d]> = A <P[a,b] P[c,d]> + A^-1 <P[a,d] P[b,c]> (KnotTheory's convention).
// Computed by contracting the diagram crossing by crossing while keeping a map from the
// planar matchings of the open edge ends to Laurent polynomials, choosing at each step the
// crossing that keeps that boundary smallest. Cost grows with 2^n only for wide diagrams;
// for the boundary widths of knot diagrams up to ~40 crossings it is milliseconds.
// Throws tangled::Error if the boundary exceeds 25 open ends or a coefficient overflows.
Laurent KauffmanBracket(const GaussCode& closed_code);

// The Jones polynomial V(t) = (-A^3)^(-w) <D> at A = t^(-1/4); V(unknot) = 1. With this
// convention the right-handed (positive) trefoil has V = t + t^3 - t^4, as in KnotInfo.
Laurent JonesPolynomial(const GaussCode& closed_code);

// The Alexander polynomial: determinant of the (n-1)x(n-1) Alexander matrix (Fox
// calculus on the Wirtinger presentation) by fraction-free Bareiss elimination over
// Z[t], normalised to lowest power t^0 and Δ(1) = +1.
Laurent AlexanderPolynomial(const GaussCode& closed_code);

// The Jones polynomial, in A (V = this at A = t^(-1/4) up to the usual factor), of the
// 0-framed 2-parallel of the knot: the two-component link of the knot and a push-off with
// linking number 0, both oriented alike. A knot invariant finer than V: it tells apart
// table knots that share Jones and Alexander (docs/KNOTS.md, "Ties"). Mirror: A -> 1/A.
Laurent TwoCableJones(const GaussCode& closed_code);

// The writhe: sum of crossing signs.
int Writhe(const GaussCode& code);

}  // namespace tangled::knot
