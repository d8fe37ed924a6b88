// Internal: the text primitives of the readers, from the core text module (core/text.hpp),
// under the names the io readers use.
#pragma once

#include "core/text.hpp"

namespace afm::io::detail {

using text::cell_count_error;
using text::entry_location;
using text::LineCursor;
using text::next_meta_pair_start;
using text::number_cell;
using text::parse_double;
using text::require_text;
using text::split_cells;
using text::trim;
using text::without_bom;

}  // namespace afm::io::detail
