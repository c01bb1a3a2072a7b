# A model to tune: a classification tree (rpart) on rpart's `kyphosis` data (81 children after
# spinal surgery; did a kyphosis remain?), scored by the misclassification rate of a k-fold
# cross-validation. The folds are drawn with sample(), so the seed that spotlang sends (and
# spotlang_worker.R passes to set.seed before each call) decides them: a different seed is a
# different estimate of the same error, which is why the spec says `noise = true`.

suppressPackageStartupMessages(library(rpart))

cv_error <- function(cp, minsplit, minbucket, maxdepth, split, folds) {
  data <- rpart::kyphosis
  fold <- sample(rep_len(seq_len(folds), nrow(data)))
  wrong <- 0
  leaves <- numeric(folds)
  for (k in seq_len(folds)) {
    fit <- rpart(Kyphosis ~ Age + Number + Start, data = data[fold != k, ],
                 method = "class", parms = list(split = split),
                 control = rpart.control(cp = cp, minsplit = minsplit, minbucket = minbucket,
                                         maxdepth = maxdepth, xval = 0))
    held_out <- data[fold == k, ]
    wrong <- wrong + sum(predict(fit, held_out, type = "class") != held_out$Kyphosis)
    leaves[k] <- sum(fit$frame$var == "<leaf>")
  }
  # y: smaller is better; info: kept beside the value in spotlang's journal.
  list(y = wrong / nrow(data), info = list(leaves = mean(leaves)))
}
