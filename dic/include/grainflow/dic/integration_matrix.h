#pragma once
// The integration matrix of paper A (fig. 13): each usable facet receives the mean of the
// usable facets in the k x k block (k odd) centred on it; at the edges of the field the
// block is cut and the mean taken over what it holds. Facets that are not usable keep
// their status and values and do not contribute.
//
// Threading: pure function.

#include <vector>

#include "grainflow/dic/field.h"

namespace grainflow::dic {

// Averages `values` (one per facet, row-major nx x ny) in place. k = 1 is the identity.
// Throws ConfigError for an even or non-positive k.
void apply_integration_matrix(std::vector<double>& values, const Field& field, int k);

// ConfigError for an even or non-positive k (the sizes every function here accepts).
void check_integration_matrix_size(int k);

// Applies it to u, v and the four gradients of `field`.
void apply_integration_matrix(Field& field, int k);

}  // namespace grainflow::dic
