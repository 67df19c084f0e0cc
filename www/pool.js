// @ts-check
// A pool of Web Workers running www/worker.js (one per core, navigator.hardwareConcurrency), for
// the batch table: each job is one worker request in worker.js's protocol ({id, type, ...});
// progress messages go to the job's callback, the result or error settles its promise. Jobs wait
// in a queue and go to a worker with room. Each worker is given up to `depth` jobs at once, so it
// reads the next ride's file (the browser does that I/O off the worker's thread) while it parses
// and estimates the current one. A worker that traps (a fatal error) is replaced.

/**
 * @typedef {{ type: string, payload: object, onProgress?: (msg: any) => void,
 *   resolve: (msg: any) => void, reject: (e: Error) => void }} Job
 * @typedef {{ worker: Worker, jobs: Map<number, Job> }} Slot
 */

export class WorkerPool {
  /**
   * @param {URL} url the worker script
   * @param {number} size how many workers (at least 1)
   * @param {number} [depth] jobs given to one worker at once (at least 1)
   */
  constructor(url, size, depth = 2) {
    this.url = url;
    this.size = Math.max(1, Math.floor(size));
    this.depth = Math.max(1, Math.floor(depth));
    /** @type {Job[]} */
    this.queue = [];
    /** @type {Slot[]} */
    this.slots = [];
    this.nextId = 1;
    for (let i = 0; i < this.size; i++) {
      /** @type {Slot} */
      const slot = { worker: /** @type {any} */ (null), jobs: new Map() };
      this.attach(slot);
      this.slots.push(slot);
    }
  }

  /** Starts a fresh worker in the slot. @param {Slot} slot */
  attach(slot) {
    slot.worker = new Worker(this.url, { type: "module" });
    slot.worker.onmessage = ({ data }) => this.onMessage(slot, data);
    slot.worker.onerror = (e) => {
      e.preventDefault?.();
      this.fail(slot, null, new Error(`a worker stopped: ${e.message ?? "unknown error"}`), true);
    };
  }

  /**
   * Queues one request; resolves with the worker's answer, rejects with its error.
   * @param {string} type
   * @param {object} payload
   * @param {(msg: any) => void} [onProgress]
   * @returns {Promise<any>}
   */
  run(type, payload, onProgress) {
    return new Promise((resolve, reject) => {
      this.queue.push({ type, payload, onProgress, resolve, reject });
      this.dispatch();
    });
  }

  /** Hands queued jobs to workers, the least busy first, up to `depth` each. */
  dispatch() {
    while (this.queue.length) {
      const slot = this.slots.reduce((a, b) => (b.jobs.size < a.jobs.size ? b : a));
      if (slot.jobs.size >= this.depth) return;
      const job = /** @type {Job} */ (this.queue.shift());
      const id = this.nextId++;
      slot.jobs.set(id, job);
      slot.worker.postMessage({ id, type: job.type, ...job.payload });
    }
  }

  /** @param {Slot} slot */
  onMessage(slot, msg) {
    if (msg.type === "error" && msg.request === "init") {
      this.fail(slot, null, new Error(msg.message), true);
      return;
    }
    const job = slot.jobs.get(msg.id);
    if (!job) return; // "ready", or an answer to a job already failed
    if (msg.type === "progress") {
      job.onProgress?.(msg);
      return;
    }
    if (msg.type === "error") {
      this.fail(slot, msg.id, new Error(msg.message), msg.fatal);
      return;
    }
    slot.jobs.delete(msg.id);
    job.resolve(msg);
    this.dispatch();
  }

  /**
   * One job failed (id), or the whole worker (id null). A fatal error replaces the worker, and
   * every job it had fails with it.
   * @param {Slot} slot
   * @param {number | null} id
   * @param {Error} err
   * @param {boolean} fatal
   */
  fail(slot, id, err, fatal) {
    const failed = fatal ? [...slot.jobs.keys()] : id == null ? [] : [id];
    const jobs = failed.map((k) => slot.jobs.get(k));
    for (const k of failed) slot.jobs.delete(k);
    if (fatal) {
      slot.worker.terminate();
      this.attach(slot);
    }
    for (const job of jobs) job?.reject(err);
    this.dispatch();
  }

  /** Stops every worker; queued and running jobs reject with a `cancelled` error. */
  terminate() {
    const err = Object.assign(new Error("cancelled"), { cancelled: true });
    for (const slot of this.slots) {
      slot.worker.terminate();
      for (const job of slot.jobs.values()) job.reject(err);
      slot.jobs.clear();
    }
    for (const job of this.queue.splice(0)) job.reject(err);
  }
}
