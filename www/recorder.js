// @ts-check
// IndexedDB persistence of everything the live page receives, so a closed or crashed tab loses
// nothing. The raw records (notification bytes, motion events, GNSS speeds, with their ride-clock
// times) are stored in chunks; the wasm assembler is deterministic, so replaying them rebuilds the
// same rows, gaps and estimator state. The recording stays until the user discards it.
//
// Stores: "meta" (key "current": {started_epoch_ms, updated_epoch_ms, records, chunks, notes}),
//         "chunks" (auto keys: {records: [...]}) — a record is
//         {k: "ble", uuid, t_s, bytes} | {k: "motion", t_s, acc, rot, interval_ms} | {k: "geo", t_s, speed_mps}.

const DB_NAME = "veloframe-live";
const DB_VERSION = 1;

function req(r) {
  return new Promise((ok, fail) => {
    r.onsuccess = () => ok(r.result);
    r.onerror = () => fail(r.error);
  });
}

function done(tx) {
  return new Promise((ok, fail) => {
    tx.oncomplete = () => ok();
    tx.onerror = () => fail(tx.error);
    tx.onabort = () => fail(tx.error ?? new Error("IndexedDB transaction aborted"));
  });
}

export class Recorder {
  /** Opens (and creates) the database. Rejects with a readable Error where IndexedDB is missing. */
  static async open() {
    if (!globalThis.indexedDB)
      throw new Error("This browser has no IndexedDB: the recording is kept in memory only.");
    const open = indexedDB.open(DB_NAME, DB_VERSION);
    open.onupgradeneeded = () => {
      const db = open.result;
      if (!db.objectStoreNames.contains("meta")) db.createObjectStore("meta");
      if (!db.objectStoreNames.contains("chunks"))
        db.createObjectStore("chunks", { autoIncrement: true });
    };
    const db = await req(open);
    return new Recorder(db);
  }

  constructor(db) {
    this.db = db;
    this.buffer = [];
    this.meta = null;
    this.flushing = Promise.resolve();
  }

  /** The stored recording's meta, or null when there is none. */
  async stored() {
    const tx = this.db.transaction("meta", "readonly");
    return (await req(tx.objectStore("meta").get("current"))) ?? null;
  }

  /** Starts a new recording (the old one must have been discarded or resumed). */
  async begin(startedEpochMs) {
    this.meta = {
      started_epoch_ms: startedEpochMs,
      updated_epoch_ms: Date.now(),
      records: 0,
      chunks: 0,
      notes: [],
    };
    const tx = this.db.transaction("meta", "readwrite");
    tx.objectStore("meta").put(this.meta, "current");
    await done(tx);
  }

  /** Continues the stored recording (after `loadAll`). */
  resume(meta) {
    this.meta = meta;
  }

  /** Queues a record; `flush` writes the queue in one transaction. */
  append(record) {
    if (!this.meta) return;
    this.buffer.push(record);
  }

  /** A page event worth keeping with the recording (connects, disconnects), at ride time t_s. */
  note(t_s, text) {
    if (!this.meta) return;
    this.meta.notes.push({ t_s, text });
  }

  /** Writes the queued records (one chunk) and the meta. Serialised: calls wait for each other. */
  flush() {
    this.flushing = this.flushing.then(async () => {
      if (!this.meta) return;
      const records = this.buffer;
      this.buffer = [];
      const tx = this.db.transaction(["meta", "chunks"], "readwrite");
      if (records.length) {
        tx.objectStore("chunks").add({ records });
        this.meta.records += records.length;
        this.meta.chunks += 1;
      }
      this.meta.updated_epoch_ms = Date.now();
      tx.objectStore("meta").put(this.meta, "current");
      await done(tx);
    });
    return this.flushing;
  }

  /** Every stored record, in the order received. */
  async loadAll() {
    const tx = this.db.transaction("chunks", "readonly");
    const chunks = await req(tx.objectStore("chunks").getAll());
    return chunks.flatMap((c) => c.records);
  }

  /** Deletes the stored recording. */
  async discard() {
    await this.flushing.catch(() => {});
    this.buffer = [];
    this.meta = null;
    const tx = this.db.transaction(["meta", "chunks"], "readwrite");
    tx.objectStore("meta").clear();
    tx.objectStore("chunks").clear();
    await done(tx);
  }
}
