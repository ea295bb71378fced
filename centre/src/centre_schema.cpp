#include <string>

#include "palpa/centre/centre_schema.h"
#include "palpa/data/sample_fields.h"

namespace palpa::centre {

namespace {

// Units as in the stations' SQLite schema: lengths in mm, forces in mN, torques in mN*mm,
// times in s unless the name says otherwise. A session is keyed by the UUID its station gave
// it, so uploads from many stations never collide and a retried upload finds its rows. The
// organ and scenario are kept as snapshots (name and JSON as recorded), since the station's
// catalog may change after the session. Timestamps are TIMESTAMPTZ: stations in other time
// zones still compare.
const char* tablesV1Sql() {
  return R"sql(
CREATE TABLE schema_version (
  version INTEGER NOT NULL
);
INSERT INTO schema_version (version) VALUES (0);
CREATE TABLE stations (
  id TEXT PRIMARY KEY,
  name TEXT
);
-- Which login role uploads as which station: row-level security compares a session's
-- station_id with the one mapped here to current_user, so a station cannot claim to be
-- another by setting a variable. Only the migrating owner writes it.
CREATE TABLE station_logins (
  login TEXT PRIMARY KEY,
  station_id TEXT NOT NULL REFERENCES stations(id)
);
CREATE TABLE trainees (
  id BIGSERIAL PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  created TIMESTAMPTZ NOT NULL DEFAULT now()
);
CREATE TABLE sessions (
  uuid UUID PRIMARY KEY,
  -- The centre's own short number for a session, as a station's database numbers its own:
  -- what listings print and --session takes beside the uuid.
  id BIGSERIAL UNIQUE,
  station_id TEXT NOT NULL REFERENCES stations(id),
  trainee_id BIGINT NOT NULL REFERENCES trainees(id),
  organ_name TEXT NOT NULL,
  organ_parameters JSONB NOT NULL,
  scenario_name TEXT,
  scenario_definition JSONB,
  device TEXT NOT NULL,
  app_version TEXT NOT NULL,
  parameters JSONB NOT NULL,
  started TIMESTAMPTZ NOT NULL,
  ended TIMESTAMPTZ,
  status TEXT NOT NULL CHECK (status IN ('running', 'completed', 'interrupted', 'failed')),
  sample_count BIGINT NOT NULL DEFAULT 0,
  score DOUBLE PRECISION CHECK (score IS NULL OR (score >= 0 AND score <= 100)),
  breakdown JSONB,
  scored_at TIMESTAMPTZ,
  -- A scoring worker's lease: the session is its until claimed_until, then anyone's again.
  claimed_by TEXT,
  claimed_until TIMESTAMPTZ
);
CREATE INDEX sessions_by_trainee ON sessions (trainee_id, started);
CREATE INDEX sessions_by_station ON sessions (station_id, started);
CREATE INDEX sessions_unscored ON sessions (started) WHERE score IS NULL;
)sql";
}

// The samples table from kSampleFields, every column of the latest SQLite version in its
// order (tick and tool among them), so the two cannot drift. Integer columns are BIGINT NOT
// NULL (unsigned bits kept through the int64 cast, as in SQLite), Real ones DOUBLE PRECISION
// and nullable: the station stores NaN as NULL and uploads it so. Names are unquoted, so
// PostgreSQL folds them to lower case (fx_mN is fx_mn); unquoted queries find them either way.
// No foreign key: PostgreSQL checks one row at a time, a third of a COPY's time; the
// statement's check of its rows' sessions (childChecksSql) takes its place.
std::string samplesSql() {
  std::string sql =
      "CREATE TABLE samples (\n"
      "  session_uuid UUID NOT NULL,\n";
  for (const data::SampleField& field : data::kSampleFields) {
    sql += std::string("  ") + field.column +
           (field.kind == data::SampleKind::Real ? " DOUBLE PRECISION" : " BIGINT NOT NULL") +
           ",\n";
  }
  sql += "  PRIMARY KEY (session_uuid, tick, tool)\n);\n";
  return sql;
}

const char* eventsMetricsV1Sql() {
  return R"sql(
CREATE TABLE events (
  session_uuid UUID NOT NULL REFERENCES sessions(uuid) ON DELETE CASCADE,
  t_us BIGINT NOT NULL,
  kind TEXT NOT NULL,
  detail TEXT NOT NULL DEFAULT ''
);
CREATE INDEX events_by_session ON events (session_uuid, t_us);
CREATE TABLE metrics (
  session_uuid UUID NOT NULL REFERENCES sessions(uuid) ON DELETE CASCADE,
  name TEXT NOT NULL,
  value DOUBLE PRECISION,
  unit TEXT NOT NULL DEFAULT '',
  UNIQUE (session_uuid, name)
);
)sql";
}

// Group roles (NOLOGIN): a station's, an instructor's or a worker's login is made a member of
// one. Roles belong to the whole cluster, so they are created only when absent (another
// database of the cluster may have made them); the grants are this database's.
// - palpa_station uploads: INSERT on the session tables, SELECT on what the sync reads back
//   (the stations, the trainees to find an id by name, its own sessions to see what is
//   already there). Row-level security limits its sessions to those whose station_id is its
//   login's in station_logins; its samples, events and metrics to rows of those sessions, by
//   the statement check of childChecksSql (COPY refuses tables under row-level security). It
//   cannot read any session's samples, events or metrics, its own included.
// - palpa_instructor reads everything.
// - palpa_worker reads everything and writes only a session's score and its lease, and the
//   session's metrics, which a scoring replaces (DELETE, then INSERT) with its own.
// The owner (the migrating role) is not subject to the policies.
const char* rolesV1Sql() {
  return R"sql(
DO $$
DECLARE
  r TEXT;
BEGIN
  FOREACH r IN ARRAY ARRAY['palpa_station', 'palpa_instructor', 'palpa_worker'] LOOP
    IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = r) THEN
      BEGIN
        EXECUTE format('CREATE ROLE %I NOLOGIN', r);
      EXCEPTION WHEN duplicate_object THEN
        NULL;  -- created meanwhile by another database's migration
      END;
    END IF;
  END LOOP;
END
$$;

GRANT USAGE ON SCHEMA public TO palpa_station, palpa_instructor, palpa_worker;

GRANT SELECT, INSERT ON stations, trainees, sessions TO palpa_station;
GRANT INSERT ON samples, events, metrics TO palpa_station;
GRANT SELECT ON station_logins TO palpa_station;
GRANT USAGE ON SEQUENCE trainees_id_seq, sessions_id_seq TO palpa_station;

GRANT SELECT ON ALL TABLES IN SCHEMA public TO palpa_instructor, palpa_worker;
GRANT UPDATE (score, breakdown, scored_at, claimed_by, claimed_until) ON sessions
  TO palpa_worker;
GRANT INSERT, DELETE ON metrics TO palpa_worker;

ALTER TABLE sessions ENABLE ROW LEVEL SECURITY;
CREATE POLICY station_own ON sessions TO palpa_station
  USING (station_id = (SELECT l.station_id FROM station_logins l WHERE l.login = current_user))
  WITH CHECK (station_id = (SELECT l.station_id FROM station_logins l
                            WHERE l.login = current_user));
CREATE POLICY readers ON sessions FOR SELECT TO palpa_instructor, palpa_worker USING (true);
CREATE POLICY worker_scores ON sessions FOR UPDATE TO palpa_worker USING (true) WITH CHECK (true);
)sql";
}

// Rows of samples, events and metrics only for a session the inserting role can see: for a
// station, by the sessions' row-level security, one of its own; for the owner and a worker,
// any that exists. Checked once per statement over all its rows (a COPY's too), as the
// inserting role (SECURITY INVOKER), so a station cannot add rows to another's session.
std::string childChecksSql() {
  std::string sql = R"sql(
CREATE FUNCTION palpa_rows_of_visible_sessions() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
  IF EXISTS (SELECT 1 FROM new_rows n
             WHERE NOT EXISTS (SELECT 1 FROM sessions s WHERE s.uuid = n.session_uuid)) THEN
    RAISE EXCEPTION 'rows of % for a session that is not there or not this role''s',
      TG_TABLE_NAME USING ERRCODE = 'insufficient_privilege';
  END IF;
  RETURN NULL;
END
$$;
)sql";
  for (const char* table : {"samples", "events", "metrics"}) {
    sql += std::string("CREATE TRIGGER ") + table + "_of_visible_sessions AFTER INSERT ON " +
           table +
           " REFERENCING NEW TABLE AS new_rows FOR EACH STATEMENT EXECUTE FUNCTION "
           "palpa_rows_of_visible_sessions();\n";
  }
  return sql;
}

// The check that a station's rows belong to a session it may see, version 2's, for a block's
// row trigger and for the events' and metrics' statement triggers. It names public.sessions,
// with pg_temp searched last: in version 1's, a station's login could make a temporary table
// named sessions holding another station's uuid, and it stood in for the real one (temporary
// tables are searched first unless named).
const char* visibilityCheckV2Sql() {
  return R"sql(
CREATE OR REPLACE FUNCTION palpa_rows_of_visible_sessions() RETURNS trigger LANGUAGE plpgsql
SET search_path = pg_catalog, public, pg_temp AS $$
DECLARE
  visible BOOLEAN;
BEGIN
  -- Each branch is planned only when it runs: new_rows exists for statement triggers only.
  IF TG_LEVEL = 'ROW' THEN
    visible := EXISTS (SELECT 1 FROM public.sessions s WHERE s.uuid = NEW.session_uuid);
  ELSE
    visible := NOT EXISTS (SELECT 1 FROM new_rows n WHERE NOT EXISTS (
                 SELECT 1 FROM public.sessions s WHERE s.uuid = n.session_uuid));
  END IF;
  IF NOT visible THEN
    RAISE EXCEPTION 'rows of % for a session that is not there or not this role''s',
      TG_TABLE_NAME USING ERRCODE = 'insufficient_privilege';
  END IF;
  RETURN NULL;
END
$$;
)sql";
}

// Version 2: the samples in blocks of up to kSamplesPerBlock, one row a block and one array
// a column, in (tick, tool) order. A row a sample cost the server a tuple, a key entry and
// the parsing of 37 fields for each (2.6 us a sample, most of a COPY's time); a block of a
// thousand costs one tuple and one key. Its arrays go out of line compressed by lz4, not
// the default pglz: a tenth faster to store than uncompressed and smaller on disk (ids,
// counts and flags shrink to little, doubles with full mantissas barely, and lz4 gives up on
// those quickly where pglz would grind). The arrays' lengths are checked equal to the
// block's count, so the view never pads one, and the integer ones to hold no NULL. A block is
// checked against the sessions as a row (30 for a 30 s session), not through a statement's
// transition table, which would copy every array once more. `samples` stays what it was to a
// reader, a row a sample, as a view over the blocks (security_invoker: the reader's own rights on
// sample_blocks apply, so a station still reads none). The migration moves a version 1 database's
// samples into blocks, leaving those of sessions deleted since (version 1 had no foreign key;
// with 30 rows a session instead of 30,000, the blocks can afford one, and a deleted session
// takes its blocks with it). Like samplesSql, the columns are generated from kSampleFields.
std::string sampleBlocksSql() {
  std::string arrays, checks, storage, unnested, aggregates, columns;
  for (const data::SampleField& field : data::kSampleFields) {
    const std::string c = field.column;
    arrays += "  " + c +
              (field.kind == data::SampleKind::Real ? " DOUBLE PRECISION[]" : " BIGINT[]") +
              " NOT NULL,\n";
    checks +=
        std::string(checks.empty() ? "" : "\n    AND ") + "cardinality(" + c + ") = sample_count";
    if (field.kind == data::SampleKind::Integer) {
      checks += " AND array_position(" + c + ", NULL) IS NULL";
    }
    storage += "ALTER TABLE sample_blocks ALTER COLUMN " + c + " SET COMPRESSION lz4;\n";
    unnested += std::string(unnested.empty() ? "" : ", ") + "b." + c;
    aggregates += ",\n  array_agg(" + c + " ORDER BY tick, tool)";
    columns += std::string(columns.empty() ? "" : ", ") + c;
  }
  const std::string perBlock = std::to_string(kSamplesPerBlock);
  return "CREATE TABLE sample_blocks (\n"
         "  session_uuid UUID NOT NULL REFERENCES sessions(uuid) ON DELETE CASCADE,\n"
         "  block INTEGER NOT NULL CHECK (block >= 0),\n"
         "  sample_count INTEGER NOT NULL CHECK (sample_count BETWEEN 1 AND " +
         perBlock + "),\n" + arrays + "  PRIMARY KEY (session_uuid, block),\n  CHECK (" + checks +
         ")\n);\n" + storage + "INSERT INTO sample_blocks SELECT session_uuid, (n - 1) / " +
         perBlock + ", count(*)" + aggregates +
         "\nFROM (SELECT *, row_number() OVER (PARTITION BY session_uuid ORDER BY tick, tool) "
         "AS n FROM samples WHERE session_uuid IN (SELECT uuid FROM sessions)) numbered "
         "GROUP BY session_uuid, (n - 1) / " +
         perBlock + ";\n" +
         "DROP TABLE samples;\n"
         "CREATE VIEW samples WITH (security_invoker = true) AS\n"
         "  SELECT b.session_uuid, u.* FROM sample_blocks b,\n"
         "    unnest(" +
         unnested + ") AS u(" + columns + ");\n" + visibilityCheckV2Sql() +
         "CREATE TRIGGER sample_blocks_of_visible_sessions AFTER INSERT ON sample_blocks "
         "FOR EACH ROW EXECUTE FUNCTION palpa_rows_of_visible_sessions();\n"
         "GRANT INSERT ON sample_blocks TO palpa_station;\n"
         // Version 1 left it out: a station's login could not read the version, so `palpa
         // sync` failed before sending anything.
         "GRANT SELECT ON schema_version TO palpa_station;\n"
         "GRANT SELECT ON sample_blocks, samples TO palpa_instructor, palpa_worker;\n";
}

}  // namespace

std::string centreMigrationSql(int version) {
  if (version == 1) {
    return std::string(tablesV1Sql()) + samplesSql() + eventsMetricsV1Sql() + rolesV1Sql() +
           childChecksSql();
  }
  if (version == 2) return sampleBlocksSql();
  return {};
}

}  // namespace palpa::centre
