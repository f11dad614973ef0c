// roost's loop functions for the authors' aggregation experiment: the
// authors' own loop functions (CAggregation, their log unchanged) plus a
// count of leave events by what the leaving robot heard. Every tick, for
// every robot that stood (state STAY, its walk-in done) at the end of the
// previous tick: one robot-tick of exposure at (pre, k, n, ground), and a
// leave if it is no longer in STAY now. k: robots in STAY on its site at
// the end of the previous tick (counted as the authors' log counts them);
// n: the Stay messages it heard this tick (its CountNeighbours() - 1, the n
// of its leave draw); ground: how many of its four ground sensors read a
// site this tick (noiseless; with none, CheckSpot sends it away whatever
// it hears); pre: 1 while no site has held half the swarm yet. At the end
// it writes `pre k n ground ticks leaves` lines to OUTPUT.leaves, OUTPUT
// being the authors' `output` attribute. Joins likewise, to OUTPUT.joins
// (`pre k n ground ticks joins`): every robot that was walking (WALK) at
// the end of the previous tick and has a ground sensor over a site this
// tick (where WalkStep draws P_join) is one robot-tick at (pre, k, n,
// ground), k being the count on the site nearest to it, and a join if it
// is in STAY now. scripts/argos/leaves.py compares them with
// roost's (`cargo run --release -p roost --example leaves`). Build: see
// scripts/argos/README.md.
#include "loop_functions/aggregation_loop_functions/aggregation.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>
#include <vector>

using namespace argos;

namespace {
// The walk-in counters and the ground sensor are protected members of the
// authors' controller; a pointer to member taken through a derived class
// reads them without changing their code. (CheckSpot itself draws noise
// from the robot's generator: calling it would change the run.)
struct CPeek : CFootBotAggregation {
   static int CFootBotAggregation::* WalkedIn() { return &CPeek::goBlackPoint; }
   static unsigned int CFootBotAggregation::* WalkInBudget() { return &CPeek::walkInsideSpot; }
   static CFootBotMotorGroundRotZOnlySensor* CFootBotAggregation::* Ground() {
      return &CPeek::m_pcGroundZ;
   }
};

// Ground sensors that read black or white, with CheckSpot's thresholds.
unsigned int SensorsOnSite(const CFootBotAggregation& c_ctrl) {
   unsigned int unOn = 0;
   for(const auto& sRead : (c_ctrl.*CPeek::Ground())->GetReadings()) {
      if(Abs(sRead.Value) < 0.09f || Abs(sRead.Value - 1.0f) < 0.09f) ++unOn;
   }
   return unOn;
}
}  // namespace

class CLeaveEvents : public CAggregation {
public:
   void Init(TConfigurationNode& t_tree) override {
      CAggregation::Init(t_tree);
      int nSpots = 2;
      Real fBlack = 0, fWhite = 0;
      GetNodeAttribute(t_tree, "totalSpots", nSpots);
      GetNodeAttribute(t_tree, "radiusSpot", m_fSpotRadius);
      GetNodeAttribute(t_tree, "blackSpotSize", fBlack);
      GetNodeAttribute(t_tree, "whiteSpotSize", fWhite);
      GetNodeAttribute(t_tree, "output", m_strOutput);
      // The authors' Init places the spots so (aggregation.cpp).
      if(nSpots == 2) {
         m_vecSpots = {CVector2(-fBlack, 0), CVector2(fWhite, 0)};
      } else if(nSpots == 3) {
         m_vecSpots = {CVector2(-fBlack, 0), CVector2(fWhite, fWhite), CVector2(fWhite, -fWhite)};
      } else if(nSpots == 4) {
         m_vecSpots = {CVector2(-fBlack, fBlack), CVector2(-fBlack, -fBlack),
                       CVector2(fWhite, fWhite), CVector2(fWhite, -fWhite)};
      } else {
         THROW_ARGOSEXCEPTION("totalSpots " << nSpots << ": expected 2, 3 or 4");
      }
   }

   void PostStep() override {
      CAggregation::PostStep();
      CSpace::TMapPerType& tBots = GetSpace().GetEntitiesByType("foot-bot");
      const size_t unRobots = tBots.size();
      if(m_vecWasStanding.empty()) {
         m_vecWasStanding.assign(unRobots, false);
         m_vecWasK.assign(unRobots, 0);
         m_vecWasWalking.assign(unRobots, false);
         m_vecWasNearK.assign(unRobots, 0);
      }
      std::vector<int> vecSite(unRobots, -1), vecNearest(unRobots, 0);
      std::vector<bool> vecStay(unRobots, false), vecStanding(unRobots, false),
         vecWalking(unRobots, false);
      std::vector<unsigned int> vecCount(m_vecSpots.size(), 0);
      size_t i = 0;
      for(auto& it : tBots) {
         CFootBotEntity& cBot = *any_cast<CFootBotEntity*>(it.second);
         auto& cCtrl = static_cast<CFootBotAggregation&>(cBot.GetControllableEntity().GetController());
         const CVector3& cWhere = cBot.GetEmbodiedEntity().GetOriginAnchor().Position;
         CVector2 cAt(cWhere.GetX(), cWhere.GetY());
         for(size_t s = 1; s < m_vecSpots.size(); ++s) {
            if((m_vecSpots[s] - cAt).Length() < (m_vecSpots[vecNearest[i]] - cAt).Length()) {
               vecNearest[i] = s;
            }
         }
         vecWalking[i] = cCtrl.GetStateStep() == "WALK";
         if(cCtrl.GetStateStep() == "STAY") {
            vecStay[i] = true;
            // StayStep's own test, `goBlackPoint < walkInsideSpot`: int
            // against unsigned int, so an unsigned comparison. A runaway
            // walk-in's budget grows by half at each grey reading, past
            // 2^31; a signed comparison would call it standing.
            vecStanding[i] = static_cast<unsigned int>(cCtrl.*CPeek::WalkedIn()) >=
                             cCtrl.*CPeek::WalkInBudget();
            for(size_t s = 0; s < m_vecSpots.size(); ++s) {
               if((m_vecSpots[s] - cAt).Length() <= m_fSpotRadius) {
                  vecSite[i] = s;
                  ++vecCount[s];
               }
            }
         }
         if(m_vecWasStanding[i]) {
            auto tKey = std::make_tuple(m_bWasPre, m_vecWasK[i], cCtrl.CountNeighbours() - 1,
                                        SensorsOnSite(cCtrl));
            auto& tCell = m_mapLeaves[tKey];
            ++tCell.first;
            if(!vecStay[i]) ++tCell.second;
         }
         if(m_vecWasWalking[i]) {
            unsigned int unGround = SensorsOnSite(cCtrl);
            if(unGround > 0) {
               auto& tCell = m_mapJoins[std::make_tuple(m_bWasPre, m_vecWasNearK[i],
                                                        cCtrl.CountNeighbours() - 1, unGround)];
               ++tCell.first;
               if(vecStay[i]) ++tCell.second;
            }
         }
         ++i;
      }
      for(unsigned int unC : vecCount) {
         if(2 * unC >= unRobots) m_bHalfSeen = true;
      }
      for(i = 0; i < unRobots; ++i) {
         m_vecWasStanding[i] = vecStanding[i];
         m_vecWasK[i] = vecSite[i] < 0 ? 0 : vecCount[vecSite[i]];
         m_vecWasWalking[i] = vecWalking[i];
         m_vecWasNearK[i] = vecCount[vecNearest[i]];
      }
      m_bWasPre = !m_bHalfSeen;
   }

   void Destroy() override {
      Write(m_mapLeaves, "leaves");
      Write(m_mapJoins, "joins");
      CAggregation::Destroy();
   }

private:
   using TCells = std::map<std::tuple<bool, unsigned int, unsigned int, unsigned int>,
                           std::pair<unsigned long, unsigned long>>;

   void Write(const TCells& t_cells, const std::string& str_event) {
      std::string strPath = m_strOutput + "." + str_event;
      std::FILE* pFile = std::fopen(strPath.c_str(), "w");
      if(pFile == nullptr) {
         THROW_ARGOSEXCEPTION("cannot write " << strPath);
      }
      std::fprintf(pFile, "pre k n ground ticks %s\n", str_event.c_str());
      for(auto& c : t_cells) {
         std::fprintf(pFile, "%d %u %u %u %lu %lu\n", std::get<0>(c.first) ? 1 : 0,
                      std::get<1>(c.first), std::get<2>(c.first), std::get<3>(c.first),
                      c.second.first, c.second.second);
      }
      std::fclose(pFile);
   }

   std::vector<CVector2> m_vecSpots;
   Real m_fSpotRadius = 0;
   std::string m_strOutput;
   std::vector<bool> m_vecWasStanding;
   std::vector<unsigned int> m_vecWasK;
   bool m_bHalfSeen = false, m_bWasPre = true;
   std::vector<bool> m_vecWasWalking;
   std::vector<unsigned int> m_vecWasNearK;
   TCells m_mapLeaves, m_mapJoins;
};

REGISTER_LOOP_FUNCTIONS(CLeaveEvents, "aggregation_leave_events");
