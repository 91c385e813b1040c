// Stand-in for the CMS's models/lineMap.js (mongoose): initRunData.js asks it for the map of a run,
// `lineMap.findById(id).populate(...).lean().exec()`; the test hands it the map (tile types populated).
let current = null;

module.exports.useMap = (map) => {
  current = map;
};

module.exports.lineMap = {
  findById() {
    const query = {
      populate: () => query,
      lean: () => query,
      exec: async () => current,
    };
    return query;
  },
};
