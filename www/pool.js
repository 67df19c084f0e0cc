// @ts-check
// A pool of Web Workers running www/worker.js (one per core, navigator.hardwareConcurrency), for
// the batch table: each job is one worker request in worker.js's protocol ({id, type, ...});
// progress messages go to the job's callback, the result or error settles its promise. Jobs wait
// in a queue and go to the first idle worker. A worker that traps (a fatal error) is replaced.

/**
 * @typedef {{ type: string, payload: object, onProgress?: (msg: any) => void,
 *   resolve: (msg: any) => void, reject: (e: Error) => void }} Job
 * @typedef {{ worker: Worker, job: Job | null, id: number }} Slot
 */

export class WorkerPool {
  /**
   * @param {URL} url the worker script
   * @param {number} size how many workers (at least 1)
   */
  constructor(url, size) {
    this.url = url;
    this.size = Math.max(1, Math.floor(size));
    /** @type {Job[]} */
    this.queue = [];
    /** @type {Slot[]} */
    this.slots = [];
    this.nextId = 1;
    for (let i = 0; i < this.size; i++) this.slots.push(this.spawn());
  }

  /** @returns {Slot} */
  spawn() {
    /** @type {Slot} */
    const slot = { worker: /** @type {any} */ (null), job: null, id: 0 };
    this.attach(slot);
    return slot;
  }

  /** Starts a fresh worker in the slot. @param {Slot} slot */
  attach(slot) {
    slot.worker = new Worker(this.url, { type: "module" });
    slot.worker.onmessage = ({ data }) => this.onMessage(slot, data);
    slot.worker.onerror = (e) => {
      e.preventDefault?.();
      this.fail(slot, new Error(`a worker stopped: ${e.message ?? "unknown error"}`), true);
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

  dispatch() {
    for (const slot of this.slots) {
      if (slot.job || !this.queue.length) continue;
      const job = /** @type {Job} */ (this.queue.shift());
      slot.job = job;
      slot.id = this.nextId++;
      slot.worker.postMessage({ id: slot.id, type: job.type, ...job.payload });
    }
  }

  /** @param {Slot} slot */
  onMessage(slot, msg) {
    if (msg.type === "ready" || msg.id !== slot.id || !slot.job) {
      if (msg.type === "error" && msg.request === "init")
        this.fail(slot, new Error(msg.message), true);
      return;
    }
    if (msg.type === "progress") {
      slot.job.onProgress?.(msg);
      return;
    }
    if (msg.type === "error") {
      this.fail(slot, new Error(msg.message), msg.fatal);
      return;
    }
    const job = slot.job;
    slot.job = null;
    job.resolve(msg);
    this.dispatch();
  }

  /**
   * @param {Slot} slot
   * @param {Error} err
   * @param {boolean} fatal the worker is unusable: replace it
   */
  fail(slot, err, fatal) {
    const job = slot.job;
    slot.job = null;
    if (fatal) {
      slot.worker.terminate();
      this.attach(slot);
    }
    job?.reject(err);
    this.dispatch();
  }

  /** Stops every worker; queued and running jobs reject with a `cancelled` error. */
  terminate() {
    const err = Object.assign(new Error("cancelled"), { cancelled: true });
    for (const slot of this.slots) {
      slot.worker.terminate();
      slot.job?.reject(err);
      slot.job = null;
    }
    for (const job of this.queue.splice(0)) job.reject(err);
  }
}
