#pragma once

// The samples table, described once: each column of a recorded ServoSample with its unit, its
// kind and the member that holds it. The schema's later columns, the store's bind and read
// code and the sample dumps are all generated from this list.
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>

#include "palpa/core/servo_sample.h"

namespace palpa::data {

// X(column, unit, kind, member, since), one line a column, in the table's column order:
// - column: the SQLite column, the CSV header and the JSON key;
// - unit: "" for counts, bits, enums and ids;
// - kind: Integer (INTEGER NOT NULL: unsigned and enum values are cast, their bits kept) or
//   Real (REAL: doubles and floats, NaN stored as NULL, floats widened exactly);
// - member: the ServoSample member (an lvalue) the column is read from and written to;
// - since: the schema version that added it. Version 1's columns are in schemaV1Sql()
//   verbatim; a later one is added by its version's migration, generated from this line.
// `tool` (version 5) follows `tick` because it is part of the key: SQLite 3.40's
// integrity_check misreads a WITHOUT ROWID table whose key columns are not its first ones.
// Adding a field: its ServoSample member, one line here with since = a new kSchemaVersion
// (schema.h), and the servo loop filling it in.
#define PALPA_SAMPLE_FIELDS(X)                          \
  X("tick", "", Integer, tick, 1)                       \
  X("tool", "", Integer, hand, 5)                       \
  X("t_s", "s", Real, time_s, 1)                        \
  X("x_mm", "mm", Real, position_mm[0], 1)              \
  X("y_mm", "mm", Real, position_mm[1], 1)              \
  X("z_mm", "mm", Real, position_mm[2], 1)              \
  X("qw", "1", Real, orientation[0], 1)                 \
  X("qx", "1", Real, orientation[1], 1)                 \
  X("qy", "1", Real, orientation[2], 1)                 \
  X("qz", "1", Real, orientation[3], 1)                 \
  X("buttons", "", Integer, buttons, 1)                 \
  X("fx_mN", "mN", Real, force_mN[0], 1)                \
  X("fy_mN", "mN", Real, force_mN[1], 1)                \
  X("fz_mN", "mN", Real, force_mN[2], 1)                \
  X("tx_mNmm", "mN*mm", Real, torque_mNmm[0], 1)        \
  X("ty_mNmm", "mN*mm", Real, torque_mNmm[1], 1)        \
  X("tz_mNmm", "mN*mm", Real, torque_mNmm[2], 1)        \
  X("sim_fx_mN", "mN", Real, simForce_mN[0], 1)         \
  X("sim_fy_mN", "mN", Real, simForce_mN[1], 1)         \
  X("sim_fz_mN", "mN", Real, simForce_mN[2], 1)         \
  X("sim_tx_mNmm", "mN*mm", Real, simTorque_mNmm[0], 1) \
  X("sim_ty_mNmm", "mN*mm", Real, simTorque_mNmm[1], 1) \
  X("sim_tz_mNmm", "mN*mm", Real, simTorque_mNmm[2], 1) \
  X("tool_state", "", Integer, tool, 1)                 \
  X("tool_events", "", Integer, toolEvents, 1)          \
  X("safety_events", "", Integer, safetyEvents, 1)      \
  X("max_strain", "1", Real, maxStrain, 1)              \
  X("period_us", "us", Real, period_us, 1)              \
  X("busy_us", "us", Real, busy_us, 1)                  \
  X("grasp_id", "", Integer, graspId, 1)                \
  X("cg_iterations", "", Integer, cgIterations, 3)      \
  X("grip_mN", "mN", Real, grip_mN, 4)                  \
  X("contact_x_mm", "mm", Real, contact_mm[0], 4)       \
  X("contact_y_mm", "mm", Real, contact_mm[1], 4)       \
  X("contact_z_mm", "mm", Real, contact_mm[2], 4)       \
  X("damage", "1", Real, damage, 4)

enum class SampleKind : std::uint8_t { Integer, Real };

struct SampleField {
  const char* column;
  const char* unit;
  SampleKind kind;
  int since;  // schema version
};

inline constexpr SampleField kSampleFields[] = {
#define PALPA_SAMPLE_FIELD(column, unit, kind, member, since) \
  {column, unit, SampleKind::kind, since},
    PALPA_SAMPLE_FIELDS(PALPA_SAMPLE_FIELD)
#undef PALPA_SAMPLE_FIELD
};
inline constexpr int kSampleFieldCount = static_cast<int>(std::size(kSampleFields));

namespace sample_kind {
// What a column of each kind is carried as between the sample and SQLite or a dump.
using Integer = std::int64_t;
using Real = double;
}  // namespace sample_kind

// Calls visit(column index, value) for every column in order, value as std::int64_t for an
// Integer column and as double for a Real one. Inlined into the caller: no table look-up.
template <class Visit>
inline void visitSample(const core::ServoSample& s, Visit&& visit) {
  int k = 0;
#define PALPA_SAMPLE_VISIT(column, unit, kind, member, since) \
  visit(k++, static_cast<sample_kind::kind>(s.member));
  PALPA_SAMPLE_FIELDS(PALPA_SAMPLE_VISIT)
#undef PALPA_SAMPLE_VISIT
}

// Fills every column of `s` in order from readInteger(column index) -> std::int64_t or
// readReal(column index) -> double, by the column's kind; the casts back restore the bits
// visitSample's casts kept.
template <class ReadInteger, class ReadReal>
inline void assignSample(core::ServoSample& s, ReadInteger&& readInteger, ReadReal&& readReal) {
  int k = 0;
#define PALPA_SAMPLE_ASSIGN(column, unit, kind, member, since) \
  s.member = static_cast<std::remove_cvref_t<decltype(s.member)>>(read##kind(k++));
  PALPA_SAMPLE_FIELDS(PALPA_SAMPLE_ASSIGN)
#undef PALPA_SAMPLE_ASSIGN
}

// The column names in order, separated by ", ".
inline std::string sampleColumnList() {
  std::string list;
  for (const SampleField& field : kSampleFields) {
    if (!list.empty()) list += ", ";
    list += field.column;
  }
  return list;
}

}  // namespace palpa::data
