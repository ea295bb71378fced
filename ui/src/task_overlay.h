#pragma once

#include <vtkActor.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "palpa/ui/task_marker.h"

class vtkRenderer;

namespace palpa::ui {

// The task drawn in the overlay layer (over the organ, so that a pulled lobe never hides
// it): a marker on the target, the tolerance ring, the motion asked for in white, and the part
// done over it in green, thicker.
class TaskOverlay {
 public:
  explicit TaskOverlay(vtkRenderer* overlay);
  void set(const TaskMarker* task);   // null: none
  void setProgress(double progress);  // 0..1 of the task; NaN: none yet

 private:
  // The path of the task's motion from its start to `fraction` of it, as a polyline.
  void path(double fraction, vtkPoints* points, vtkPolyData* line) const;

  TaskMarker m_task;
  bool m_shown = false;
  vtkNew<vtkActor> m_marker, m_ring, m_goal, m_done, m_goalHead, m_doneHead;
  vtkNew<vtkPoints> m_ringPoints, m_goalPoints, m_donePoints;
  vtkNew<vtkPolyData> m_ringLine, m_goalLine, m_doneLine;
};

}  // namespace palpa::ui
