/* An older akf-ilcd's akfilc/loop_stats, as far as a monitor can tell: writes one LoopStats of
 * the type before LoopStats.service (tests/ops/akfilc_loop_stats_v1.idl) for machine "gantry-old"
 * on domain argv[1] (Cyclone's defaults, i.e. CYCLONEDDS_URI), then waits argv[2] seconds so that
 * a reader can get it. Exit 0, or 1 when DDS refused. */
#include <dds/dds.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "akfilc_loop_stats_v1.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: old_loop_stats_writer DOMAIN SECONDS\n");
    return 2;
  }
  const dds_entity_t p = dds_create_participant((dds_domainid_t)atoi(argv[1]), NULL, NULL);
  if (p < 0) return 1;
  /* The QoS of src/dds/domain.cpp for the topic. */
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  const dds_entity_t t =
      dds_create_topic(p, &akfilc_dds_LoopStats_desc, "akfilc/loop_stats", q, NULL);
  const dds_entity_t w = t < 0 ? t : dds_create_writer(p, t, q, NULL);
  dds_delete_qos(q);
  if (w < 0) return 1;
  akfilc_dds_LoopStats m;
  memset(&m, 0, sizeof m);
  m.machine_id = "gantry-old";
  m.trial = 7;
  m.since_start.cycles = 1234;
  m.since_start.wakeup_p99_us = 56.0;
  m.stamp_ns = 1;
  if (dds_write(w, &m) < 0) return 1;
  fprintf(stderr, "old_loop_stats_writer: written\n");
  dds_sleepfor(DDS_SECS(atoi(argv[2])));
  dds_delete(p);
  return 0;
}
