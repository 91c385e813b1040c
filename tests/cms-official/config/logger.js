// Stand-in for the CMS's config/logger.js (winston): the vendored helpers only log.
const quiet = { debug() {}, info() {}, warn() {}, error() {} };
module.exports.mainLogger = quiet;
