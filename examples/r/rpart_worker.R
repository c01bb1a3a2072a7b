# The glue: three lines turn cv_error() into a spotlang worker (see README.md).
source("spotlang_worker.R")
source("rpart_cv.R")
serve(function(params, seed) do.call(cv_error, params))
